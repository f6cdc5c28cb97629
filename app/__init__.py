"""redundancy-lab's user-facing side: the command line, and the viser dashboard.

``core`` does the numerics; this package parses input, formats output and draws.
"""
