# Shared variant defaults and daylight presets. A scene's `variants:` list names entries of
# `variants` below (or defines its own mappings, optionally `base:` on one of them).
# Variant keys (defaults in parentheses): ceiling all|none|near|far (all), daylight
# none|sunny|cloudy|rainy|morning (cloudy), shutters (false = open), curtains (false = open),
# projector, lamps, night (false), brightness (1.0), chairs {count, offset [m], yaw_deg},
# cabinets_open_deg (0), clutter (false = extra clutter hidden), ground (list; needs a rebuild).
# Ground features (built by sim.world.ground, bevelled, geoms named ground/...): type ramp|threshold|
# carpet|bump, pos [x, y] (centre, m; relative: true = offset from the scene's default pose),
# yaw_deg (direction of travel), size [along, across] (m), height (m), angle_deg (ramps: slope;
# default run of each slope 0.35 size[0]), bevel (thresholds, carpets: run of the bevels, m).
# Limits the robot crosses (checked unless allow_steep: true): ramp slopes <= 8 deg, thresholds
# <= 1.8 cm, carpets <= 1.5 cm, bumps <= 2 cm high, bevels <= 40 deg, bump chords >= 4 heights.
# allow_steep: true allows up to 20 deg ramps, 5 cm thresholds, 3 cm carpets, 8 cm bumps, any
# bevel: the robot may get stuck on them. Limits hold for crossing along size[0]: ramp sides and
# threshold/bump ends are vertical, and the robot does not climb them.
variants:
  lights-on: {description: "ceiling lights on, cloudy daylight"}
  lights-off: {ceiling: none, description: "ceiling lights off, cloudy daylight through the windows"}
  lights-near: {ceiling: near, daylight: rainy, description: "only the ceiling lights nearer the capture area"}
  lights-far: {ceiling: far, daylight: rainy, description: "only the ceiling lights farther from the capture area"}
  sunny: {ceiling: none, daylight: sunny, description: "direct sun through the windows, lights off"}
  cloudy: {ceiling: none, daylight: cloudy, description: "overcast daylight, lights off"}
  rainy: {ceiling: none, daylight: rainy, description: "dark rainy daylight, lights off"}
  morning: {ceiling: none, daylight: morning, description: "low warm morning sun, lights off"}
  shutters: {ceiling: all, daylight: sunny, shutters: true, description: "shutters closed, ceiling lights on"}
  curtains: {ceiling: none, daylight: sunny, curtains: true, description: "curtains drawn against the sun"}
  projector: {ceiling: none, daylight: cloudy, shutters: true, projector: true, description: "dark room, projector on the screen"}
  point-lights: {ceiling: none, daylight: none, lamps: true, description: "only desk/floor lamps (point lights)"}
  night: {ceiling: none, daylight: none, night: true, description: "night: only one dim source"}
  chairs-moved: {chairs: {count: 0, offset: [0.35, -0.25], yaw_deg: 30}, description: "all chairs moved"}
  chair-moved: {chairs: {count: 1, offset: [0.4, -0.3], yaw_deg: 35}, description: "one chair moved"}
  cabinets-open: {cabinets_open_deg: 80, description: "cabinet doors opened"}
  clutter-added: {clutter: true, description: "extra objects on the floor"}
  ramp: {ground: [{type: ramp, relative: true, pos: [0.8, 0.0], size: [1.2, 0.8], height: 0.04}], description: "ramp up and down, 5.4 deg slopes, 4 cm high (rebuild)"}
  threshold: {ground: [{type: threshold, relative: true, pos: [0.5, 0.0], size: [0.09, 0.9], height: 0.015}], description: "bevelled door threshold, 1.5 cm (rebuild)"}
  carpet: {ground: [{type: carpet, relative: true, pos: [0.0, 0.0], size: [1.6, 1.2], height: 0.015}], description: "carpet, 1.5 cm, bevelled edges (rebuild)"}
  bump: {ground: [{type: bump, relative: true, pos: [0.5, 0.0], size: [0.3, 0.9], height: 0.02}], description: "rounded floor bump, 2 cm (rebuild)"}

# Daylight presets: RGB diffuse of the sun (directional) and of the window spot lights, global
# ambient, sky colour and emission seen through the windows, sun elevation/azimuth (deg; azimuth
# relative to the first window's inward normal, counter-clockwise).
daylight:
  none: {sun: [0.0, 0.0, 0.0], window: [0.0, 0.0, 0.0], ambient: [0.015, 0.015, 0.02], sky: [0.02, 0.025, 0.05], sky_emission: 0.0, elevation_deg: 40, azimuth_deg: 0}
  sunny: {sun: [0.5, 0.47, 0.4], window: [0.8, 0.75, 0.65], ambient: [0.24, 0.24, 0.24], sky: [0.55, 0.72, 1.0], sky_emission: 1.0, elevation_deg: 40, azimuth_deg: 25}
  cloudy: {sun: [0.15, 0.15, 0.16], window: [0.35, 0.35, 0.37], ambient: [0.2, 0.2, 0.21], sky: [0.82, 0.83, 0.86], sky_emission: 0.8, elevation_deg: 60, azimuth_deg: 0}
  rainy: {sun: [0.04, 0.04, 0.05], window: [0.16, 0.16, 0.18], ambient: [0.11, 0.11, 0.12], sky: [0.42, 0.44, 0.48], sky_emission: 0.5, elevation_deg: 60, azimuth_deg: 0}
  morning: {sun: [0.5, 0.32, 0.15], window: [0.65, 0.45, 0.24], ambient: [0.15, 0.13, 0.11], sky: [1.0, 0.72, 0.45], sky_emission: 0.9, elevation_deg: 12, azimuth_deg: -40}

# Artificial sources: ceiling (per light, times lights.intensity), projector, lamps, night light.
sources:
  ceiling_ambient: 0.04
  projector: [0.9, 0.9, 0.85]
  screen_emission: 0.9
  lamp: [1.4, 1.2, 0.85]
  night: [1.3, 1.15, 0.9]
  shutter_factor: 0.03
  curtain_factor: 0.3
