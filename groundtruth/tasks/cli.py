"""``--scheduler ADDRESS`` and ``--workers N``, shared by ``ssgi report``, ``sweep`` and
``reference``."""
from __future__ import annotations

import click


def cluster_options(f):
    f = click.option("--workers", type=int, default=None, metavar="N",
                     help="Start an embedded Dask LocalCluster of N worker processes on "
                          "127.0.0.1 (one Mitsuba render each, cores/N Dr.Jit threads each) "
                          "for the references.")(f)
    return click.option("--scheduler", default=None, metavar="ADDRESS",
                        help="Render the references on an existing Dask cluster: "
                             "tcp://HOST:PORT or a scheduler file. This process keeps the "
                             "cache and runs the GL renderer.")(f)
