"""panonav image consumers: preprocessing, distances, Visual Compass, MinWarping, metrics."""
