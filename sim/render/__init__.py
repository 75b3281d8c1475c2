"""Rendering: five-face cube rig, GL context, remap maps, panorama renderer, HDR, benchmark.

Import submodules directly (``sim.render.renderer``, ``sim.render.cube_rig``); this package
imports nothing heavy itself so that importing it never touches OpenGL.
"""
