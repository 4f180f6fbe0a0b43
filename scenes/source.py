"""Where a scene comes from: resolving SCENE arguments, its declared parameters, its hash.

The XML is *read* here only for what Mitsuba does not expose after loading: the names and
default values of its ``<default>`` parameters (so a bad ``--set`` is refused by name) and the
files it references (so the content hash changes when a mesh or texture does).
"""
from __future__ import annotations

import hashlib
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from . import registry
from .errors import SceneError

HASH_VERSION = 1  # bump when what goes into the hash changes


@dataclass(frozen=True)
class SceneSource:
    """A resolved SCENE argument."""

    path: Path
    info: registry.SceneInfo | None  # None for a user's XML file

    @property
    def name(self) -> str:
        return self.info.name if self.info else self.path.stem


#: A user's scene is named by its file's stem, which names output files too
#: (``<name>.<method>.<image>.png``): at most this many bytes, no control characters.
MAX_NAME_BYTES = 160
#: A scene file (the XML itself; meshes and textures are separate files) of more than this is
#: not a scene description.
MAX_XML_BYTES = 64 << 20
#: Elements nest a few levels in a scene (scene > shape > bsdf > bsdf > texture > rgb: the
#: library's deepest is 5); Mitsuba's loader takes time and memory exponential in the depth of
#: objects nested in objects (50 levels: more than 15 GB and minutes), so deeper is refused.
MAX_NESTING = 12


def resolve(spec: str | Path) -> SceneSource:
    """A built-in scene name or a path to any Mitsuba 3 XML file."""
    text = str(spec)
    info = registry.get(text)
    if info is not None:
        return SceneSource(info.path, info)
    if not text.strip() or "\0" in text:
        raise SceneError(f"SCENE must be a built-in name ({', '.join(registry.names())}) or an "
                         f"XML file; got {text!r}")
    path = Path(text).expanduser()
    if path.suffix.lower() == ".xml" or path.exists():
        if not path.exists():
            raise SceneError(f"scene file {path} does not exist")
        if not path.is_file():
            raise SceneError(f"scene file {path} is not a regular file (a directory or a device)")
        check_name(path)
        return SceneSource(path.resolve(), None)
    raise SceneError(f"unknown scene {text!r}: not a built-in scene ({', '.join(registry.names())})"
                     " and not an XML file")


def check_name(path: Path) -> None:
    """A user's scene name (the file's stem) must be usable in output file names and in
    one-line messages."""
    stem = path.stem
    size = len(stem.encode("utf-8", "surrogateescape"))
    if not stem.strip() or size > MAX_NAME_BYTES:
        raise SceneError(f"{path}: a scene is named by its file's stem, which must be 1 to "
                         f"{MAX_NAME_BYTES} bytes; got {size}")
    if any(ord(ch) < 32 or ord(ch) == 127 for ch in stem):
        raise SceneError(f"{path}: the file name holds a control character; rename the file")
    try:
        stem.encode("utf-8")
    except UnicodeEncodeError:
        raise SceneError(f"{path!s}: the file name is not valid UTF-8; rename the file") from None


def check_file(source: SceneSource) -> None:
    """Before Mitsuba opens anything: the scene file and every file it references are regular
    files of a sane size (a device such as /dev/zero would be read forever)."""
    path = source.path
    size = path.stat().st_size
    if size > MAX_XML_BYTES:
        raise SceneError(f"{path}: a scene file of {size} bytes (the limit is "
                         f"{MAX_XML_BYTES >> 20} MiB; meshes belong in their own files)")
    _check_nesting(path)
    for ref in referenced_files(path):
        if ref.exists() and not ref.is_file():
            raise SceneError(f"{path}: referenced file {ref} is not a regular file (a "
                             "directory or a device)")
        if ref.suffix.lower() == ".xml" and ref.is_file():
            _check_nesting(ref)


def _check_nesting(path: Path) -> None:
    deepest, stack = 0, [(_parse(path), 1)]
    while stack:
        el, depth = stack.pop()
        deepest = max(deepest, depth)
        if deepest > MAX_NESTING:
            raise SceneError(f"{path}: elements nest more than {MAX_NESTING} deep (at <{el.tag}>)"
                             "; a scene's plugins nest a few levels (shape > bsdf > texture)")
        stack.extend((child, depth + 1) for child in el)


def _parse(path: Path) -> ET.Element:
    if path.exists() and not path.is_file():
        raise SceneError(f"{path} is not a regular file (a directory or a device)")
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise SceneError(f"{path}: malformed XML: {exc}") from None
    except (OSError, UnicodeError, ValueError) as exc:
        raise SceneError(f"{path}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None


def declared_defaults(path: Path) -> dict[str, str]:
    """``<default name=... value=...>`` declarations, in file order."""
    return {el.get("name"): el.get("value") for el in _parse(path).iter("default")
            if el.get("name") is not None}


def check_sample_counts(path: Path, parameters: dict[str, str]) -> None:
    """Before Mitsuba loads the scene: every sampler's ``sample_count`` is at least 1. Mitsuba
    3.9's ``multijitter`` divides by it: a count of 0 kills the process (SIGFPE) as it loads.
    A ``$name`` count is checked at each value it may take: ``parameters[name]`` when given,
    else every ``<default>`` of that name in the file and the files it includes (which one
    Mitsuba takes is its business; none of them may be 0)."""
    files = [path] + [p for p in referenced_files(path)
                      if p.suffix.lower() == ".xml" and p.is_file()]
    trees = [(f, _parse(f)) for f in files]
    for f, root in trees:
        for sampler in root.iter("sampler"):
            for el in sampler:
                if el.tag != "integer" or el.get("name") != "sample_count":
                    continue
                text = (el.get("value") or "").strip()
                name = text[1:] if text.startswith("$") else None
                if name is None:
                    values = [(text, "")]
                elif name in parameters:
                    values = [(str(parameters[name]), f" (scene parameter {name!r})")]
                else:
                    values = [(d.get("value") or "", f" (default {name!r})") for _, r in trees
                              for d in r.iter("default") if d.get("name") == name]
                for value, origin in values:
                    try:
                        count = int(value.strip())
                    except ValueError:
                        continue  # not a number: Mitsuba refuses it with its own message
                    if count < 1:
                        raise SceneError(f"{f}: a sampler's sample_count must be at least 1; "
                                         f"got {value.strip()}{origin}, sampler "
                                         f"{sampler.get('type')!r}")


def referenced_files(path: Path, _seen: set | None = None) -> list[Path]:
    """Files named by ``filename`` parameters and ``<include>`` elements (followed into the
    included files), resolved as Mitsuba does: relative to the XML that names them."""
    seen = set() if _seen is None else _seen
    files = []
    for el in _parse(path).iter():
        if el.tag == "string" and el.get("name") == "filename" and el.get("value"):
            name = el.get("value")
        elif el.tag == "include" and el.get("filename"):
            name = el.get("filename")
        else:
            continue
        if "\0" in name:
            raise SceneError(f"{path}: a file name holds a NUL character: {name!r}")
        p = Path(name) if Path(name).is_absolute() else path.parent / name
        files.append(p)
        if el.tag == "include" and p.suffix.lower() == ".xml" and p.is_file() and p not in seen:
            seen.add(p)
            files += referenced_files(p, seen)
    return files


def check_parameters(path: Path, parameters: dict) -> dict[str, str]:
    """Validate ``--set``-style overrides against the file's defaults; values as strings."""
    defaults = declared_defaults(path)
    checked = {}
    for key, value in parameters.items():
        if key not in defaults:
            have = ", ".join(defaults) or "none"
            raise SceneError(f"{path.name}: no scene parameter {key!r} (declared: {have})")
        text = str(value)
        try:
            number = float(text)
        except ValueError:
            number = None
        if number is not None and not math.isfinite(number):
            raise SceneError(f"{path.name}: scene parameter {key!r} must be finite; got {text}")
        checked[key] = text
    return checked


def content_hash(path: Path, parameters: dict, resolution: tuple[int, int] | None) -> str:
    """SHA-256 over the XML, every file it references, the parameters and the resolution."""
    h = hashlib.sha256(f"ssgi-scene-v{HASH_VERSION}\n".encode())
    h.update(path.read_bytes())
    for ref in referenced_files(path):
        h.update(f"\nfile:{ref.name}\n".encode("utf-8", "surrogateescape"))
        try:
            if not ref.is_file():
                raise OSError
            h.update(ref.read_bytes())
        except OSError:
            raise SceneError(f"{path}: referenced file {ref} cannot be read") from None
    for key in sorted(parameters):
        h.update(f"\nparam:{key}={parameters[key]}".encode("utf-8", "surrogateescape"))
    h.update(f"\nres:{resolution}".encode())
    return h.hexdigest()
