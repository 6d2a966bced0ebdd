# Every parameter of contourfollow-ros, with its default. Use with
#   contourfollow-ros --ros-args --params-file config/contourfollow.yaml
# or `ros2 launch contourfollow follow.launch.py params_file:=...`.
contourfollow:
  ros__parameters:
    preset: default              # controller preset (contourfollow check-gains --preset NAME)
    params_file: ''              # YAML of controller parameters applied to the preset ('' for none)
    d_des_m: 0.0                 # desired distance to the contour, m (0: the preset's)
    v_mps: 0.0                   # forward speed, m/s (0: the preset's)
    accel_max_mps2: 0.0          # deceleration the base can count on, m/s^2 (0: the preset's, 0.5)
    side: auto                   # right, left or auto
    scan_topic: /scan            # sensor_msgs/LaserScan in
    odom_topic: /odom            # nav_msgs/Odometry in
    cmd_vel_topic: /cmd_vel      # geometry_msgs/Twist (or TwistStamped) out
    status_topic: /contourfollow/status  # std_msgs/String holding the status JSON
    scan_timeout_s: 0.5          # no scan for this long: zero command by then at the latest
    watchdog_period_s: 0.1       # how often that is checked, s (< scan_timeout_s)
    odom_tolerance_s: 0.2        # no odometry within this of a scan's stamp: zero command
    odom_jump_m: 0.5             # odometry moving more than this between two messages: stop, start afresh
    laser_x_m: 0.0               # laser pose in base_link (x, y, yaw)
    laser_y_m: 0.0
    laser_yaw_rad: 0.0
    cmd_vel_stamped: false       # true: geometry_msgs/TwistStamped (Nav2's default in Jazzy)
    use_sim_time: false          # true: follow /clock (with contourfollow ros-sim --sim-time)
