# umbra engine configuration: every parameter, its default and unit.
resolution_m: 0.25  # lane grid cell size (m)
sensor_range_m: 60  # sensor disc radius (m)
sensor_fov_deg: 360  # field of view around the ego heading (deg); 360 = all around
sensor_height_m: 1.5  # sensor height for OctoMap occluders (m)
occluder_band_m: 1  # OctoMap voxels within +- this of the sensor height occlude (m)
bicycles_occlude: false  # whether bicycles block the view
tracking: true  # occlusion tracking (false: occluded = not visible now)
update_every: 1  # tracking update every K steps, dt = K * scenario dt
speed_urban_mps: 5.5555555555555554  # propagation speed on urban lanelets (m/s)
speed_sidewalk_mps: 1.5  # on sidewalks and crosswalks, both directions (m/s)
speed_country_mps: 22.222222222222221  # on country roads (m/s)
speed_highway_mps: 27.777777777777779  # on highways and interstates (m/s)
speed_other_mps: 5.5555555555555554  # on lanelets of any other type (m/s)
speed_from_limit: false  # use a lanelet's speed limit where it has one
lateral_speed_mps: 0  # spread across the lane (m/s)
max_cells: 50000000  # budget: most lane grid cells a scenario may need
max_columns: 512  # budget: most cells across one lane
threads: 0  # worker threads, 0 = all cores
polygon_road_buffer_m: 5  # polygon variant: obstacles are visible within this of the road (m)
polygon_min_area_m2: 1  # polygon variant: tracked occluded pieces of at most this area are dropped (m2)
polygon_chain_length_m: 500  # polygon variant: lane chains merge successors until at least this long (m)
polygon_sensor_vertices: 256  # polygon variant: vertices of the sensor disc polygon
polygon_circle_vertices: 64  # polygon variant: vertices of an obstacle circle's polygon
polygon_buffer_quadrant_segments: 8  # polygon variant: segments per quarter circle of the tracking buffer
polygon_max_chains: 100000  # polygon variant budget: most lane chains a road network may have
