# A level pad at z = -0.03 m in I, 50 m x 12 m.
# Plane design (docs/design.md "Formats"): read by dozer-mapping as `design.file`, and by a
# scenario's `design:` (config/scenarios/design_pad_undulating.yaml).
plane:
  name: design_pad_undulating
  point_I: [15.0, 0.0, -0.03]     # [m] in I
  mainfall_azimuth_deg: 90.0    # [deg] the mainfall runs east: +x of I
  mainfall: 0.0               # [m/m]
  cross_slope: 0.0              # [m/m]
  half_length: 25.0             # [m] x from -10 to 40
  half_width: 6.0               # [m] y from -6 to 6
