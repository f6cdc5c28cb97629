"""redundancy-lab: globally optimal redundancy resolution of a planar arm on cyclic tasks.

The import package is assembled from the repository's top-level folders (see
``pyproject.toml``): :mod:`redundancy_lab.core` is the headless solver (``core/``),
:mod:`redundancy_lab.app` the command line and the viser dashboard (``app/``).
"""

__version__ = "0.1.0"
