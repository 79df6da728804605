# sim_node parameters, and the one source of its defaults (the node declares these values).
# `/**:` applies to any node name and namespace:
#   ros2 run shroudfan_sim sim_node --ros-args --params-file config/sim.yaml [-r __ns:=/uav1]
# Live: can be changed at run time (ros2 param set); the others are read-only (start only).
/**:
  ros__parameters:
    vehicle_config: ""          # empty: the packaged config/vehicle.yaml; vehicle_measured.yaml: the measured-data vehicle
    rate_hz: 400.0              # Hz, fixed integration rate (RK4), 10-4000
    publish_rate_hz: 100.0      # Hz, odom, wrench*, rotor_inflow, /clock in sim time; divides rate_hz (live)
    real_time_factor: 1.0       # 1 = wall clock, 0 = as fast as possible, up to 100 (live)
    lockstep: false             # true: integrate from t only with every lockstep input stamped t (live)
    lockstep_inputs: controls   # comma-separated: controls, deck_pose, wind (live)
    end_time: 0.0               # s of sim time at which the integration ends, the state held; 0: never (live)
    lockstep_timeout: 0.0       # wall s without a lockstep input before exiting (3); 0: wait on (live)
    publish_clock: true         # publish /clock (the node owns sim time)
    command_timeout: 0.5        # s without a command before the failsafe; 0 = never (live)
    failsafe: hold_trim         # hold_trim (the initial trim) or hold_last (live)
    initial:
      mode: air                 # air (trimmed at initial.h_over_r) or deck (resting on it)
      x: 0.0                    # m, ENU east
      y: 0.0                    # m, ENU north
      heading: 1.5707963        # rad, ENU yaw (0: facing east; pi/2: facing north, the demo course)
      speed: 0.0                # m/s along the heading (air), 0-60
      h_over_r: 5.4545          # c.g. height over the deck / rotor radius R = 0.55 m (3 m)
      deck_height: 0.0          # m, ENU z of the deck
    deck:                       # the deck deck_pose gives: a finite flight deck, the sea beyond
      aft_length: 0.0           # m from the deck_pose point (the spot) aft to the edge; 0: no edge
      fore_length: 0.0          # m forward to the edge (0: none)
      half_width: 0.0           # m to each side edge (0: none); all 0: the deck plane is unbounded
      beyond_height: 0.0        # m, ENU z of the flat surface beyond the edges (the mean sea level)
    odom_frame: odom
    base_frame: base_link
    frame_prefix: auto          # before base_frame and the sensor frames: auto = the namespace ("uav1/" under /uav1)
    record_bag: ""              # a directory (must not exist): record a rosbag2 of every published topic
    record_storage: sqlite3     # sqlite3 or mcap
    warn_throttle_s: 2.0        # s between repeated warnings of one kind (live)
    wind:
      speed: 0.0                # m/s at 10 m above the sea (log profile); 0: calm
      direction_from: 1.5707963 # rad, ENU yaw the wind blows from (pi/2: from the north)
      turbulence: none          # none, dryden or von_karman (MIL-F-8785C)
      seed: 0                   # turbulence seed (an integer)
    sensors:                    # the sensor topics (world/sensors.py, config/sensors.yaml)
      enabled: true             # false: no imu, range, fix, deck_relative at all
      imu: true                 # sensor_msgs/Imu, base_link (FLU), 200 Hz
      range: true               # sensor_msgs/Range, the downward laser altimeter, 50 Hz
      fix: true                 # sensor_msgs/NavSatFix, WGS-84, 5 Hz
      deck_relative: true       # geometry_msgs/PoseStamped in the deck frame, 20 Hz
      noise: true               # false: perfect sensors (no noise, no bias)
      seed: 0                   # noise seed (an integer)
      config: ""                # sensors YAML; empty: the packaged config/sensors.yaml
      origin_latitude: 38.2861  # deg, WGS-84, of the odom origin (as config/sensors.yaml fix.origin)
      origin_longitude: -76.4117  # deg
      origin_altitude: 0.0      # m above the WGS-84 ellipsoid
