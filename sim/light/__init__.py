"""Baked global illumination: emitters, light-map atlas, ray-cast transport, cache and display."""
