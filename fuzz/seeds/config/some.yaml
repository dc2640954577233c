resolution_m: 0.5
sensor_range_m: 40
sensor_fov_deg: 120
tracking: false
update_every: 3
lateral_speed_mps: 1.0
threads: 2
