# Parameters of the g25_monitor nodes (ROS 2 params file: --ros-args --params-file).
# The values are the defaults the nodes declare; each line says what it is. A value set
# otherwise on purpose says so in its comment: 'override: why' (test_node_parameters.py).
# The keys /**/simulator_node and /**/fatigue_node apply under any namespace (-r __ns:=/NS,
# launch namespace:=NS). Parameters marked "run time" in docs/INTERFACE.md section 7 can be
# set while a node runs (ros2 param set); all others are read-only.
/**/simulator_node:
  ros__parameters:
    params_file: ''  # gangway parameter file (schema of config/g25.yaml); empty: the bundled config/g25.yaml
    initial_luff_rad: 0.0  # [-0.4363, 0.4363] luff angle held before the first joint command (rad, + raises the tip)
    initial_slew_rad: 0.0  # [-3.14159, 3.14159] slew angle held before the first joint command (rad)
    initial_telescope_m: 25.0  # [16, 25] gangway length held before the first joint command (m, hinge to tip)
    wind_x_m_s: 0.0  # [-60, 60] constant wind in deck x (m/s) until a wind message arrives
    wind_y_m_s: 0.0  # [-60, 60] constant wind in deck y (m/s) until a wind message arrives
    wind_z_m_s: 0.0  # [-60, 60] constant wind in deck z (m/s) until a wind message arrives
    reorder_window_s: 0.2  # [0, 10] deck samples wait this much stamp time for late joint commands and wind, so that those apply in stamp order (s); outputs come that much later
    max_reorder_window_s: 10.0  # [0, 60] after an input that arrived behind later deck samples the reorder window grows to reorder_window_s plus its lag, up to this (s): a node that falls behind gets each topic as late as its queue is deep
    max_future_s: 5.0  # [0.01, 86400] an input stamped more than this after the node clock (ROS time, s) is refused as stamp_future
    max_gap_s: 5.0  # [0.01, 3600] a longer interval between deck samples (stamp time, s) ends a record: the dynamics restart at the pose and in the motion commanded
    output_rate_hz: 0.0  # [0, 1000] rate of tip deflection and base stress in stamp time (Hz); 0: one output per deck sample
    time_step_s: 0.0025  # [0.0001, 0.02] internal Newmark time step (s)
    newmark_beta: 0.25  # [0, 0.5] Newmark beta (0.25: average acceleration)
    newmark_gamma: 0.5  # [0.5, 1] Newmark gamma
    vertical_modes: 6  # [1, 40] modes kept in the vertical plane
    horizontal_modes: 10  # [1, 40] modes kept in the horizontal plane (bending and torsion)
    length_spacing_m: 0.1  # [0.01, 1] spacing of the precomputed gangway-length grid (m)
    dead_weight: true  # include gravity: outputs are total, not only dynamic, values
    luff_drive: 'kinematic'  # 'kinematic' (follow the commanded luff) or 'torque' (driven by the luff effort)
    slew_drive: 'kinematic'  # 'kinematic' (follow the commanded slew) or 'torque' (driven by the slew effort)
    speed_resolution_m_s: 0.05  # [0.001, 1] telescope speed step at which the system matrices are refactorized (m/s)
    wind_resolution_m_s: 0.25  # [0.01, 10] wind speed step at which the aerodynamic damping is refactorized (m/s)
    max_wind_m_s: 80.0  # [1, 200] wind normal to the boom above this damps as at this speed (its drag load stays exact) (m/s)
    wind_drag: 'linear'  # 'linear' (eq. 2.9, with aerodynamic damping) or 'quadratic' (eq. 2.8, per node)
    angular_acceleration_cutoff_hz: 2.0  # [0.01, 50] low-pass cut-off of the deck angular acceleration differentiated from the gyro (Hz)
    wind_spread: false  # spread the measured wind over the boom as a turbulent field conditioned on it (Frøya spectrum, Davenport coherence), acting wind_spread_latency_s late; false: uniform, at once
    wind_sensor_m: 0.0  # [0, 100] distance of the wind sensor from the hinge along the boom, where the spread field is the measured wind (m)
    wind_spread_seed: 0  # [0, 2147483647] seed of the spread field's noise
    wind_spread_latency_s: 20.0  # [5, 120] the spread wind acts this much stamp time late: the field conditioned on the measurement that long after (s)
    residual_window_s: 60.0  # [1, 3600] the residual between the model's and the measured base strain (g25/measured/base_strain) is taken over this much stamp time (s)
    mode_tracking_period_s: 60.0  # [1, 86400] the first vertical mode is identified from the measured base strain this often (s, wall time)
    mode_tracking_window_s: 300.0  # [30, 3600] the first vertical mode is identified from at most the last this much stamp time of measured strain at one gangway length (s)
    mode_tracking_min_s: 120.0  # [30, 3600] the first vertical mode is identified once the gangway has stood at one length for this much stamp time (s)
    mode_drift_threshold: 0.05  # [0.001, 0.5] a tracked first vertical mode this much below the model's (relative) is a WARN: a stiffness loss (a loose pin, a crack); it clears above 0.8 of it
    deck_stale_s: 0.5  # [0.01, 3600] deck motion older than this (s, wall time) raises a diagnostics warning
    joint_stale_s: 2.0  # [0.01, 86400] joint commands older than this (s, wall time), or none yet, raise a diagnostics warning
    diagnostics_period_s: 1.0  # [0.1, 60] period of /diagnostics (s, wall time)
    reject_log_period_s: 5.0  # [0, 3600] at most one log line per this many seconds about refused messages (the counters count them all)
/**/fatigue_node:
  ros__parameters:
    params_file: ''  # gangway parameter file (schema of config/g25.yaml) whose material.youngs_modulus_pa makes the measured base strain stress; empty: the bundled config/g25.yaml
    state_path: ''  # fatigue state file: resumed at start, saved every checkpoint_interval_s, on shutdown and on ~/save_state; empty: ~/.local/state/g25_monitor/<node's fully qualified name, '/' as '.'>/fatigue_state.json
    checkpoint_interval_s: 10.0  # [0.1, 86400] stamp time between state saves (s); a kill loses at most this much accumulation
    start_new_state: false  # operator acknowledgement: begin a new state when the state file is corrupt, mismatched or was moved aside (the old file is kept)
    sn_curve: 'B1'  # S-N curve: 'B1'...'W3' with ':air', ':seawater-cp' or ':free-corrosion', or 'm=4,log_a=15.117'
    stress_concentration_factor: 1.0  # [1, 20] SCF on the nominal stress range
    design_fatigue_factor: 1.0  # [1, 10] DFF on the damage (D = 1 is the design limit)
    thickness_m: 0.025  # [0.001, 0.5] plate thickness for the RP-C203 thickness correction (m)
    hysteresis_pa: 0.0  # [0, 1e+08] rainflow reversal gate (Pa): smaller reversals are not counted
    max_future_s: 5.0  # [0.01, 86400] a base-stress sample stamped more than this after the node clock (ROS time, s) is refused as stamp_future
    max_gap_s: 5.0  # [0.01, 3600] a longer interval between base-stress samples (stamp time, s) is a gap, not covered time (as the simulator's max_gap_s)
    damage_per_operational_cycle: 0.0  # [0, 1] damage of one operational cycle (g25 simulate operational-cycle); 0: remaining operational cycles not reported
    publish_period_s: 1.0  # [0.01, 1] period of damage and remaining life (s, wall time)
    diagnostics_period_s: 1.0  # [0.1, 60] period of /diagnostics (s, wall time)
    base_stress_stale_s: 2.0  # [0.01, 3600] base stress older than this (s, wall time) raises a diagnostics warning
    reject_log_period_s: 5.0  # [0, 3600] at most one log line per this many seconds about refused samples
    log_enabled: true  # write the MCAP log
    log_dir: ''  # folder of the MCAP log bags, one per start; empty: logs/ beside the default state file
    log_max_file_bytes: 536870912  # [1.04858e+06, 6.87195e+10] start a new file of the bag past this size
    log_max_file_duration_s: 3600.0  # [1, 604800] start a new file of the bag after this much log time (s)
    log_chunk_bytes: 65536  # [4096, 1.67772e+07] MCAP chunk size: a chunk is closed once it passes this
    log_flush_period_s: 0.5  # [0.05, 60] the open chunk is written out at least this often (s, wall time): what a kill can lose
