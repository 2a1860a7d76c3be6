# A 2 % slope rising along +x: z = 0.02 (x - 4) - 0.05 in I, 50 m x 12 m.
# Plane design (docs/design.md "Formats"): read by dozer-mapping as `design.file`, and by a
# scenario's `design:` (config/scenarios/design_slope_gentle.yaml).
plane:
  name: design_slope_gentle
  point_I: [15.0, 0.0, 0.17]     # [m] in I
  mainfall_azimuth_deg: 90.0    # [deg] the mainfall runs east: +x of I
  mainfall: 0.02               # [m/m]
  cross_slope: 0.0              # [m/m]
  half_length: 25.0             # [m] x from -10 to 40
  half_width: 6.0               # [m] y from -6 to 6
