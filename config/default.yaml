# Ace configuration: every parameter, with its unit. This file is compiled into the binaries
# as the built-in default. A file given with --config is layered on top of it and may set any
# subset of these keys (and no other); --set key.path=value overrides one value.
# Symbols follow docs/physics.md, which states every equation these constants enter.

physics:
  g: [0.0, 0.0, -9.81]     # gravitational acceleration in the world frame [m/s^2]
  rho: 1.204               # air density [kg/m^3]
  ball:
    mass: 2.7e-3           # m [kg]
    radius: 0.02           # r [m]
    c_d: 0.55              # drag coefficient [-]
    c_m_a: 0.1             # Magnus coefficient c_M = c_m_a |v| / (r |w|) - c_m_b [-]
    c_m_b: 0.001           # [-]
    magnus_min_spin: 1.0e-6  # below this |w| the Magnus force is zero (c_M divides by |w|) [rad/s]
  table:
    length: 2.74           # along x [m]
    width: 1.525           # along y [m]
    height: 0.76           # playing surface above the floor [m]
    thickness: 0.025       # top plate; a ball inside it is an invalid state [m]
    eps_a: 0.98            # restitution eps_table = eps_a - eps_b |v_z| [-]
    eps_b: 0.02            # [s/m]
    mu: 0.25               # ball-table friction coefficient [-]
    min_bounce_speed: 0.05 # a bounce slower than this normal speed ends the prediction (at rest) [m/s]
  net:
    height: 0.1525         # top of the net above the playing surface [m]
    overhang: 0.1525       # the net reaches this far beyond each side line (to the posts) [m]
  racket:
    k: 0.3                 # tangential impulse coefficient of the contact matrices [-]
    gamma1: 0.9            # restitution eps_racket = gamma1 exp(gamma2 |v_z'|) [-]
    gamma2: -0.02          # [s/m]
    residual_model: ""     # ONNX file of the learned correction to v+ and w+ (docs/physics.md); "" = none
  integration:
    max_step: 1.0e-3       # fixed RK4 step, at most this long [s]
    event_time_tolerance: 1.0e-10  # contact times are located to this [s]

robot:
  joint_dynamics:                  # eq. 9: each joint a delayed second-order tracker (docs/simulation.md)
    command_period: 0.001          # setpoint period, 1 kHz [s]
    joints:                        # in the robot's joint order; per joint: omega [rad/s], zeta_d [-], tau [s]
      rail_y:        {natural_frequency: 40.0, damping_ratio: 1.0, delay: 0.004}
      rail_x:        {natural_frequency: 40.0, damping_ratio: 1.0, delay: 0.004}
      shoulder_pan:  {natural_frequency: 60.0, damping_ratio: 0.9, delay: 0.003}
      shoulder_lift: {natural_frequency: 60.0, damping_ratio: 0.9, delay: 0.003}
      elbow:         {natural_frequency: 70.0, damping_ratio: 0.9, delay: 0.003}
      wrist_1:       {natural_frequency: 90.0, damping_ratio: 0.8, delay: 0.0025}
      wrist_2:       {natural_frequency: 90.0, damping_ratio: 0.8, delay: 0.0025}
      wrist_3:       {natural_frequency: 90.0, damping_ratio: 0.8, delay: 0.0025}
  limits:                          # operating limits per joint, in joint order, inside config/robot/ace.urdf's
    # position [m] or [rad], velocity [m/s] or [rad/s], acceleration [../s^2], jerk [../s^3]
    rail_y:        {position_min: -0.78, position_max: 0.78, velocity: 2.5, acceleration: 20.0, jerk: 1000.0}
    rail_x:        {position_min: 0.02, position_max: 0.78, velocity: 2.0, acceleration: 15.0, jerk: 800.0}
    shoulder_pan:  {position_min: -2.9, position_max: 2.9, velocity: 4.5, acceleration: 40.0, jerk: 2000.0}
    shoulder_lift: {position_min: -2.0, position_max: 2.0, velocity: 4.5, acceleration: 40.0, jerk: 2000.0}
    elbow:         {position_min: -2.5, position_max: 2.5, velocity: 5.5, acceleration: 50.0, jerk: 2500.0}
    wrist_1:       {position_min: -2.9, position_max: 2.9, velocity: 7.5, acceleration: 80.0, jerk: 4000.0}
    wrist_2:       {position_min: -2.9, position_max: 2.9, velocity: 7.5, acceleration: 80.0, jerk: 4000.0}
    wrist_3:       {position_min: -3.1, position_max: 3.1, velocity: 9.5, acceleration: 100.0, jerk: 5000.0}

sim:
  seed: 20261213               # seed of every random stream of the simulator
  sensors:                     # measurement models (docs/simulation.md, sensor models)
    ball_position:             # triangulated ball position
      period: 0.005            # one sample per camera frame, 200 Hz [s]
      latency_min: 0.008       # capture to arrival, uniform between min and max [s]
      latency_max: 0.012       # [s]
      noise_std: 0.002         # zero-mean Gaussian, per axis [m]
      dropout: 0.01            # probability that a sample is lost [-]
    spin:
      period: 0.005            # one estimate per 200 Hz frame [s]
      latency_min: 0.020       # [s]
      latency_max: 0.040       # [s]
      dropout: 0.05            # [-]
      dropout_after_contact: 0.9  # dropout within contact_blackout of a racket contact [-]
      contact_blackout: 0.030  # [s]
      magnitude_noise_std: 6.0 # precision: per sample, on |w| [rad/s]
      axis_noise_std: 0.05     # precision: per sample, on the axis [rad]
      magnitude_bias_std: 4.0  # accuracy: resampled at every contact, on |w| [rad/s]
      axis_bias_std: 0.03      # accuracy: resampled at every contact, on the axis [rad]
  cameras:                     # the simulated camera rig's detection masks (docs/perception.md, rendered masks)
    calibration: calibration   # directory of cam*.yaml files, relative to the working directory
    period: 0.005              # between triggers (200 Hz), a multiple of the command period [s]
    latency: 0.003             # exposure mid-point to the datagrams' arrival (readout, FPGA, network) [s]
    max_datagram: 1472         # UDP payload of one mask datagram [bytes]
    exposure: 0.0002           # the ball is swept over this during a frame [s]
    edge_noise: 0.3            # segmentation threshold jitter across the ball's outline, per pixel [px]
    false_blobs: 0.1           # false detections per camera and frame (Poisson) [-]
    false_blob_min_radius: 1.0 # their mean radius, uniform in [min, max] [px]
    false_blob_max_radius: 6.0 # [px]
  event_cameras:               # the GCS event cameras of `sim run --render events` (docs/spin.md, event rendering)
    threshold: 0.25            # log-intensity contrast threshold, per pixel and polarity: its mean [-]
    threshold_sigma: 0.03      # and its spread across pixels [-]
    min_threshold: 0.05        # no pixel's threshold below this [-]
    refractory_us: 2           # a pixel's events closer than this are lost [us]
    noise_rate: 0.1            # background events per pixel and second [Hz]
  shots:                       # opening shots of the episodes (docs/shots.md)
    serve_fraction: 0.3        # probability that an episode opens with a serve [-]
    human_fraction: 0.5        # probability of sampling the human dataset, else the synthetic one [-]
    synthetic_file: config/shots/synthetic.csv  # relative to the working directory
    human_file: config/shots/human.csv          # relative to the working directory
    bandwidth_scale: 1.0       # KDE bandwidth in units of Scott's rule [-]
    max_tries: 1000            # KDE samples per initial state before it is an error
    skill:                     # reward weights of the episode (eq. 10)
      p_zero: 0.3              # probability that a weight is off (w_s = 0, w_p = 0.01) [-]
      p_boundary: 0.3          # probability that a weight is at a boundary (0.01/0.99, -0.99/0.99) [-]
  table_perturbation:          # after each table contact, on every component
    v_std: 0.05                # [m/s]
    w_std: 3.0                 # [rad/s]
  robot:                       # the simulated robot (docs/simulation.md, world)
    urdf: config/robot/ace.urdf                 # relative to the working directory
    collision: config/robot/collision.yaml      # collision geometry, relative to the working directory
    ready:                     # the pose it waits in, per joint in joint order [m] or [rad]:
      rail_y: 0.0              # racket face centre at (-1.6, -0.03, 0.21), facing +x, handle up
      rail_x: 0.4
      shoulder_pan: -0.06
      shoulder_lift: 0.0
      elbow: 1.5708
      wrist_1: 1.5708
      wrist_2: 0.0
      wrist_3: 3.0816
    racket:                    # the blade the ball can hit: a disc on the racket frame's z axis
      radius: 0.08             # [m]
      thickness: 0.01          # blade and rubbers; each face thickness/2 from the centre plane [m]
    collision_margin: 0.0      # a commanded pose closer than this to a collision ends the episode [m]
  episode:
    max_duration: 3.0          # longest episode [s]
    pass_margin: 0.1           # the ball has passed once this far behind the racket face centre (-x) [m]
    gap: 0.1                   # pause between episodes, >= every latency_max and contact_blackout [s]
  reward:                      # eq. 10 (docs/simulation.md, rewards)
    miss: -1.0                 # R_miss at zero closest ball-racket distance [-]
    miss_distance_weight: 1.0  # R_miss loses this per metre of closest distance [1/m]
    miss_distance_cap: 1.0     # distance counted at most [m]
    collision: -2.0            # reward when a commanded pose collides [-]
    hit_not_returned: 0.0      # R_hit-not-returned [-]
    returned: 1.0              # R_hit-returned before the skill terms [-]
    placement_scale: 1.525     # |y_landing - y_desired| at which the placement term reaches 0 [m]
    spin_scale: 100.0          # ball-frame w_y at landing that makes the spin term 1 [rad/s]
  scripted:                    # the scripted robot of `ace-tool sim run --robot scripted`
    strike_x_near: -1.3        # it meets the ball where it is highest after its bounce between
    strike_x_far: -2.1         # these planes (equal: where it crosses the one) [m]
    swing_time: 0.3            # from the ready pose to the hit [s]
    follow_time: 0.15          # from the hit back to rest [s]
    target_depth: 0.9          # aimed landing |x| on the opponent's half [m]
    face_tilt_deg: 10.0        # racket face normal above the horizontal [deg]

log:
  compression: zstd        # MCAP chunk compression: zstd or none
  zstd_level: 3            # zstd compression level [1..19]
  chunk_size: 1048576      # uncompressed bytes per MCAP chunk [bytes]

demo:
  output: ace-demo.mcap    # MCAP log the demo writes, relative to the working directory
  duration: 10.0           # longest rally [s]
  sample_period: 0.005     # ball state logged every (200 Hz, the perception rate) [s]
  start:                   # the opponent's shot that opens the rally, world frame
    p: [1.6, 0.25, 0.15]   # [m]
    v: [-7.5, -0.5, 2.2]   # [m/s]
    w: [0.0, -80.0, 0.0]   # topspin for a ball flying towards -x (w_y < 0) [rad/s]
  strike:
    plane_x: 1.5           # a player strikes where the ball crosses |x| = plane_x after its bounce [m]
    target_depth: 0.9      # aimed landing point: |x| on the other half [m]
    target_y: 0.3          # aimed landing point: |y|, alternating sides [m]
    face_tilt_deg: 10.0    # racket face normal above the horizontal [deg]
    max_strikes: 12        # the rally stops after this many strokes

perception:
  calibration: calibration # the rig's cam*.yaml the pipeline uses, relative to the working directory
  pipeline:                # the ball's triangulation and tracking (docs/perception.md)
    deadline: 0.001        # a frame waits at most this for its cameras after its first datagram [s]
    gate: 30.0             # the ball is looked for this near its predicted centre [px]
    pixel_sigma: 0.3       # a detected centre's standard deviation per axis [px]
    acquisition_min_radius: 2.0   # without a prediction, balls of this radius .. [px]
    acquisition_max_radius: 60.0  # .. to this [px]
    inlier_threshold: 2.0  # a view agrees with a point that reprojects within this [px]
    acceleration_noise: 0.05      # the tracker's white-noise acceleration density [m^2/s^3]
    bounce_velocity_noise: 0.05   # added per velocity component at a bounce [m/s]
    measurement_floor: 0.0003     # added to a point's standard deviation per axis [m]
    lost_after: 0.1        # a track without a point for this long is lost [s]
  placement:               # ace-tool calib place: where to mount the cameras (docs/perception.md)
    towers:                # on the floor around the 14 x 7 m playing area; x [m], y [m], cameras on it
      robot_left:  {x: -7.0, y: 3.5, cameras: 1}
      robot_right: {x: -7.0, y: -3.5, cameras: 1}
      side_left:   {x: 0.0, y: 3.5, cameras: 2}
      side_right:  {x: 0.0, y: -3.5, cameras: 2}
      player_left: {x: 7.0, y: 3.5, cameras: 1}
      player_right: {x: 7.0, y: -3.5, cameras: 1}
      player_end:  {x: 7.0, y: 0.0, cameras: 1}
    lenses_mm: {wide: 6.0, standard: 8.0, tele: 12.0, long: 16.0}  # focal lengths to choose from [mm]
    pixel_size_um: 3.45    # the sensor's pixel pitch (1440 x 1080, 1/2.9") [um]
    image_width: 1440      # [px]
    image_height: 1080     # [px]
    min_height: 1.5        # mounting height on a tower, above the floor [m]
    max_height: 4.0        # [m]
    views: 3               # cameras that must see every point of the volume
    ball_radius_px: 5.0    # the least projected ball radius [px]
    search_spacing: 0.2    # the volume's grid during the search [m]
    report_spacing: 0.1    # and for the reported coverage [m]
    max_evaluations: 6000  # CMA-ES budget
    seed: 1

spin:                      # spin from the GCS events: CMax windows and fusion (docs/spin.md, replay and evaluation)
  window: 0.010            # a CMax window's length [s]
  period: 0.005            # one window per view every [s]
  start_max_age: 0.1       # CMax starts from the view's previous estimate, else the fast one, at most this old [s]
  centre:                  # the ball's centre across the line of sight, refined from the window's events
    refine: true           # false: the tracker's centre as it is
    limb_sigma: 1.0        # how far an event may sit outside the ball's limb by chance [px]
    outlier_distance: 0.003  # events farther outside the limb do not count [m]
  fusion:
    max_age: 0.03          # an estimate whose window ended longer ago is stale [s]
    cmax_max_sigma: 10.0   # CMax counts once its least certain direction's sigma is at most this [rad/s]

gcs:                       # gaze control: the three event cameras' mirrors and lenses (docs/spin.md)
  rate_hz: 500.0           # commands per second to each unit [Hz]
  home_point: [1.6, 0.0, 1.0]  # where the units look without a track: the opponent's strike [m]
  compensate_delay: true   # aim at the ball predicted one actuator lag ahead
  command_timeout: 0.01    # a unit ramps on from its last command at most this long, then holds [s]
  focal_px: 9000.0         # the telephoto's focal length (the ball 120 px across at 3 m) [px]
  entrance_pupil: 0.025    # the lens's aperture, for the defocus blur [m]
  camera_to_mirror: 0.05   # camera centre to the first mirror's pivot [m]
  mirror_spacing: 0.03     # first mirror's pivot to the second's (the aperture) [m]
  mirror:                  # both mirrors of every unit (galvanometer scanners)
    limit: 0.35            # mechanical angle either side of zero (the line of sight turns twice as far) [rad]
    max_rate: 50.0         # [rad/s]
    bandwidth: 150.0       # -3 dB of the first-order response [Hz]
    latency: 0.0005        # command sent to motion starting [s]
  lens:                    # the electrically tunable lens, as the focus distance's inverse
    min_focus: 0.0         # focused at infinity [1/m]
    max_focus: 2.0         # focused at 0.5 m [1/m]
    max_rate: 50.0         # [1/(m s)]
    bandwidth: 30.0        # [Hz]
    latency: 0.001         # [s]
  units:                   # aperture (the second mirror's pivot) [m] and boresight at zero angles
    side_right: {aperture: [0.0, -2.5, 1.2], boresight: [0.0, 1.0, -0.08]}
    side_left:  {aperture: [0.0, 2.5, 1.2], boresight: [0.0, -1.0, -0.08]}
    robot_end:  {aperture: [-3.5, 0.0, 2.0], boresight: [1.0, 0.0, -0.25]}

policy:                    # the policy step and the model-based striker (docs/policy.md)
  period: 0.008              # between policy steps: a whole number of command periods, at most the 32 ms horizon [s]
  striker:                   # `ace-tool sim run --robot striker`
    strike_x_near: -1.3      # it meets the ball where it is highest after its bounce between
    strike_x_far: -2.1       # these planes (equal: where it crosses the one) [m]
    target_depth: 0.9        # aimed landing |x| on the opponent's half [m]
    face_tilt_deg: 10.0      # racket face normal above the horizontal [deg]
    swing_time: 1.0          # the swing begins at most this long before the hit [s]
    follow_time: 0.15        # from the hit back to rest [s]
    max_velocity_fraction: 0.8  # of each joint's velocity limit the stroke may ask [-]

daemon:                    # ace-controller (docs/operations.md)
  mode: sim                # live: SocketCAN and the real sensors; sim: the simulated drives; replay: a sensor log (--log)
  lock_memory: true        # mlockall at start-up (needs CAP_IPC_LOCK or LimitMEMLOCK=infinity)
  arm_on_start: false      # enable the drives as soon as they are configured (sim and tests; live: a command arms)
  diagnostics_period: 0.1  # the CAN thread's timing and bus summary on /diagnostics/can [s]
  threads:                 # SCHED_FIFO priority (0 = SCHED_OTHER) and CPUs ([] = any); docs/operations.md
    can:        {priority: 80, cpus: []}
    supervisor: {priority: 0, cpus: []}
    recorder:   {priority: 0, cpus: []}
    telemetry:  {priority: 0, cpus: []}
    perception: {priority: 70, cpus: []}
    gcs:        {priority: 60, cpus: []}
    court:      {priority: 0, cpus: []}
  supervisor:
    period: 0.02           # how often heartbeats are checked and WATCHDOG=1 sent [s]
    stale_after: 0.1       # a thread whose heartbeat is older than this is stale: no WATCHDOG=1 [s]
  recorder:
    queue: 4096            # messages each thread-to-recorder queue holds; more are dropped and counted
  can:
    cycle: 0.001           # SYNC and setpoint period: CiA 402 interpolation period [s]
    max_bus_load: 0.7      # a bus whose worst-case cycle load is above this is refused [-]
    boot_timeout: 2.0      # drives must send their boot-up message within this [s]
    sdo_timeout: 0.05      # each configuration SDO must be answered within this [s]
    heartbeat_ms: 100      # the drives' heartbeat producer time (1017h) [ms]
    heartbeat_timeout: 0.35  # a drive silent for this long is lost [s]; also the drives' time for the master's
    master_node: 127       # the master's own heartbeat (0x700 + this), consumed by every drive (1016h); 0 = none
    master_heartbeat_ms: 50  # its period [ms]; a drive that misses it for heartbeat_timeout quick-stops (6007h = 3)
    max_missed_feedback: 10  # cycles in a row without a drive's TPDO before it is a fault
    buses:                 # live: SocketCAN interfaces; sim: in-process buses with the same timing
      can0: {interface: can0, bitrate: 1000000, data_bitrate: 5000000, fd: true}
      can1: {interface: can1, bitrate: 1000000, data_bitrate: 5000000, fd: true}
    drives:                # per joint, in the robot's joint order: bus, CANopen node id, drive counts per m or rad
      rail_y:        {bus: can0, node: 1, counts_per_unit: 1000000, velocity_offset: true}
      rail_x:        {bus: can0, node: 2, counts_per_unit: 1000000, velocity_offset: true}
      shoulder_pan:  {bus: can0, node: 3, counts_per_unit: 100000, velocity_offset: true}
      shoulder_lift: {bus: can0, node: 4, counts_per_unit: 100000, velocity_offset: true}
      elbow:         {bus: can1, node: 5, counts_per_unit: 100000, velocity_offset: true}
      wrist_1:       {bus: can1, node: 6, counts_per_unit: 100000, velocity_offset: true}
      wrist_2:       {bus: can1, node: 7, counts_per_unit: 100000, velocity_offset: true}
      wrist_3:       {bus: can1, node: 8, counts_per_unit: 100000, velocity_offset: true}
  perception:              # the cameras' mask datagrams over UDP (live and sim; replay reads them from --log)
    address: 0.0.0.0       # the IPv4 address the receiver binds
    ports: []              # one UDP port per stream ([] = no perception thread; 0 = any free port, for tests)
  court:                   # sim mode: the simulator's shots in real time, its cameras' datagrams to daemon.perception.ports
    enabled: false
  gcs:                     # the gaze-control units' command link: UDP datagrams at gcs.rate_hz (docs/protocols.md)
    address: 127.0.0.1     # the IPv4 address of the units (live) or of their simulator (sim)
    ports: []              # one UDP port per unit of gcs.units, in its order ([] = no gcs thread)
  estop:                   # the software emergency-stop input: a safety controller's run-permit frame (docs/operations.md)
    bus: none              # the bus it arrives on (a key of daemon.can.buses), or none; sim mode simulates the controller
    id: 16                 # its CAN identifier (0x010); data[0] = 1 permits motion, anything else is a stop
    timeout: 0.05          # no permit for this long is a stop (a broken wire fails safe) [s]
  telemetry:               # Fast DDS: robot state and diagnostics out, commands in (docs/operations.md)
    enabled: true
    domain: 0              # the DDS domain id (ace-tool dds --domain must match)
    period: 0.01           # robot state published at most this often; diagnostics as they come [s]
