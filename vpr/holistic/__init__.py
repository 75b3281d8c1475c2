"""Holistic methods on whole panoramas: preprocessing, distances, scale planes, the MinWarping
template, the Visual Compass and MinWarping, the numpy reference and the backends (native SIMD
kernel, torch) in :mod:`vpr.holistic.backends`. Nothing heavy is imported here."""
