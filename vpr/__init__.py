"""panonav image consumers, by role: :mod:`vpr.data` (the data contract), :mod:`vpr.holistic`
(Visual Compass, MinWarping and their backends), :mod:`vpr.metrics`, :mod:`vpr.learning` (hybrid
models, retrieval) and :mod:`vpr.evaluation` (the papers' experiments and reports)."""
