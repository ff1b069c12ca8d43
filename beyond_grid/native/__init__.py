"""The native engine: numba kernels behind `beyond_grid.engines` (issue 23).

`vm`: the interpreter for `dsl.bytecode` programs over a native state.
"""
