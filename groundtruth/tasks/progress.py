"""Progress of a distributed run on the terminal (rich, on stderr, only when it is a TTY).

One row for the references (done / submitted, cache hits said once), one row per reference
being rendered on the cluster with its passes as the worker reports them (worker events on
:data:`~.units.PROGRESS_TOPIC`), and one row for the client's steps.
"""
from __future__ import annotations

import threading


class NullMonitor:
    def start(self, description, *, hits, misses, steps, step_name):
        pass

    def event(self, event):
        pass

    def ref_done(self, task, worker, seconds):
        pass

    def step(self, done, total, job):
        pass

    def close(self):
        pass


class RichMonitor(NullMonitor):
    def __init__(self, label=None):
        self.label = label or (lambda job: "")
        self.bar = None
        self.rows: dict[str, int] = {}
        self.lock = threading.Lock()

    def start(self, description, *, hits, misses, steps, step_name):
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, \
            TimeElapsedColumn

        self.bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                            TimeElapsedColumn(), console=Console(stderr=True), transient=True)
        self.bar.start()
        self.bar.console.print(f"{description}: {hits} reference(s) from the cache, "
                               f"{misses} to render")
        self.refs = self.bar.add_task("references rendered", total=max(misses, 1) if misses
                                      else 1, completed=0 if misses else 1)
        self.steps = self.bar.add_task(step_name, total=steps)

    def event(self, event):
        if self.bar is None:
            return
        _, msg = event
        with self.lock:
            key = msg["key"]
            if key not in self.rows:
                self.rows[key] = self.bar.add_task(f"  {msg['label']} @ {msg['worker']}",
                                                   total=msg["total"])
            self.bar.update(self.rows[key], completed=msg["done"], total=msg["total"],
                            description=f"  {msg['label']} @ {msg['worker']}")

    def ref_done(self, task, worker, seconds):
        if self.bar is None:
            return
        with self.lock:
            row = self.rows.pop(task.key, None)
            if row is not None:
                self.bar.remove_task(row)
            self.bar.advance(self.refs)
            if worker is None:
                self.bar.console.print(f"[red]{task.label} failed")

    def step(self, done, total, job):
        if self.bar is not None:
            self.bar.update(self.steps, completed=done,
                            description=self.label(job) if job is not None else "done")

    def close(self):
        if self.bar is not None:
            self.bar.stop()
            self.bar = None


def monitor_for_terminal(label=None):
    """A RichMonitor when stderr is a terminal, else a NullMonitor (quiet when piped)."""
    import sys

    return RichMonitor(label) if sys.stderr.isatty() else NullMonitor()
