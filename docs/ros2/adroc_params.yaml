adroc:
  ros__parameters:
    name: paper
    description: Values stated in the paper; released-code values where the paper
      is silent
    drp:
      rate_hz: 20.0
      observation_timeout_s: 1.0
      box_target_ratio: 0.3
      pose_target_ratio: 0.2
      target_point: mean
      diver_label: diver
      label_match: contains
      min_box_confidence: 0.0
      min_shoulder_confidence: 0.1
      miss: clear
      age_from: capture
      timeout_inclusive: true
      target_rounding: none
      edge_box_pd: use
      edge_margin_fraction: 0.01
    controller:
      rate_hz: 10.0
      drp_timeout_s: 1.0
      speed_cap: 0.6
      min_samples: 3
      reset_on_enable: true
      reset_on_timeout: true
      update: on_drp
      derivative: filtered
      deadzone_on: error
      drp_age_from: observation
      drp_timeout_inclusive: true
      surge:
        kp: 0.5
        ki: 0.0
        kd: 0.0
        derivative_tau_s: 0.1
        integral_limit: 1.0
        deadzone: 1.0e-05
        sign: 1.0
        integral_zone: 0.0
        conditional_integration: false
      yaw:
        kp: 0.8
        ki: 0.0
        kd: 0.04
        derivative_tau_s: 0.1
        integral_limit: 1.0
        deadzone: 0.001
        sign: 1.0
        integral_zone: 0.0
        conditional_integration: false
      pitch:
        kp: 0.7
        ki: 0.0
        kd: 0.21
        derivative_tau_s: 0.1
        integral_limit: 1.0
        deadzone: 0.0001
        sign: -1.0
        integral_zone: 0.0
        conditional_integration: false
      schedule:
        enabled: false
        pd_low: 0.2
        pd_high: 1.0
        surge_at_low: 1.0
        surge_at_high: 1.0
        yaw_at_low: 1.0
        yaw_at_high: 1.0
        pitch_at_low: 1.0
        pitch_at_high: 1.0
      surge_profile:
        enabled: false
        deceleration_m_s2: 0.3
        nominal_ideal_distance_m: 1.5
        full_speed_m_s: 1.5
        speed_exponent: 0.5
        brake_zone: 0.05
        max_command: 1.0
        speed_gain: 0.0
        speed_tau_s: 0.3
        lead_s: 0.0
      yaw_first:
        enabled: false
        start: 0.1
        stop: 0.25
      proximity_guard:
        max_pseudo_distance: 0.0
        reverse_command: 1.0
      degraded:
        enabled: false
        tau_s: 0.2
        min_setpoint: 0.15
        min_bearing_rate: 0.15
        max_bearing_rate: 0.9
        detect_s: 1.2
        switch_error: 0.05
        recover_error: 0.2
        weak_ratio: 0.17
        min_pulse: 0.1
        phase_timeout_s: 3.0
      max_recede_per_s: 0.0
    state_machine:
      rate_hz: 10.0
      visible_timeout_s: 1.0
      visible_timeout_inclusive: true
      drp_age_from: observation
      approach_checks: visible_first
      stability:
        policy: mean_error
        samples: 5
        min_samples: 0
        window_s: 1.0
        tolerance_x: 0.1
        tolerance_y: 0.1
        tolerance_pd: 0.1
        clear_on_transition: true
        distinct_observations: true
        exit_scale: 1.5
        max_std_x: 0.04
        max_std_y: 0.04
        max_std_pd: 0.05
        require_calibrated_box: false
        require_frontal: false
        frontal_wait_s: 0.0
        max_pd_rate_per_s: 0.0
      search:
        behaviour: pulsed_yaw
        yaw: 0.2
        on_s: 1.0
        off_s: 1.1
        on_ticks: 10
        off_ticks: 11
        restart_on_entry: true
        hfov_deg: 64.0
        detector_rate_hz: 15.0
        frames_in_view: 30
        yaw_rate_full_rad_s: 0.77
        yaw_rate_exponent: 0.5
        expand_first_deg: 45.0
        expand_step_deg: 45.0
        handover_min_observations: 3
        surge_while_turning: 0.0
      conclude_behaviour: stop
      hold_max_surge: 0.0
    perception:
      detector:
        enabled: false
        backend: darknet
        cfg_path: ''
        weights_path: ''
        model_path: ''
        names_path: ''
        input_size_px: 0
        confidence_threshold: 0.25
        nms_iou_threshold: 0.45
        class_filter: diver
        letterbox: true
        layout: auto
        rate_hz: 15.0
        threads: 0
        max_detections: 20
      pose:
        enabled: true
        backend: mediapipe
        model_path: ''
        input_size_px: 0
        confidence_threshold: 0.25
        nms_iou_threshold: 0.45
        crop_to_box: false
        crop_margin: 0.2
        tracking: true
        rate_hz: 10.0
        threads: 0
    watchdog:
      max_clock_jump_s: 1.0
      perception_timeout_s: 1.0
      max_frame_lead_s: 0.5
      max_pending_frames: 256
    pilot:
      mode: hold
      rate_hz: 10.0
    vehicle_link:
      connection: udpin:0.0.0.0:14550
      mode: stabilize
      rate_hz: 10.0
      output: manual-control
      channel_map: ardusub
      pitch_axis: heave
      pwm_per_unit_us: 400.0
      connect_timeout_s: 10.0
      heartbeat_timeout_s: 2.0
      command_timeout_s: 0.5
      perception_timeout_s: 1.0
      stall_timeout_s: 2.0
    targeting:
      policy: single
      target_id: 0
      min_hits: 3
      birth_confidence: 0.5
      track_timeout_s: 2.0
      gate_distance: 0.5
      gate_growth_per_s: 1.0
      gate_age_from: match
      rematch_shoulders_s: 0.0
      rematch_at_rest: false
      cut_track_gate: false
      gate_scale: 2.0
      velocity_gain: 0.5
      rechoice_margin: 0.0
      rechoice_measure: score
      rechoice_dwell_s: 1.0
      rechoice_median_s: 1.0
      rechoice_within_s: 0.0
      rechoice_below_score: 0.0
    filter:
      kind: none
      target_noise: 0.02
      box_pd_noise: 0.08
      pose_pd_noise: 0.05
      target_accel_noise: 0.5
      pd_accel_noise: 0.3
      initial_rate_std: 0.3
      yaw_per_command: 0.7
      pitch_per_command: 0.0
      surge_per_command: 0.0
      gate_probability: 0.999
      max_rejections: 5
      max_predict_s: 0.0
      restart_after_s: 1.0
      max_pd_rate_per_s: 0.0
      restart_far_margin: 0.0
      max_near_rejections: 0
      near_restart_needs_near_drp: false
      pose_foreshortening: fuse
      foreshortening_margin: 0.15
    calibration:
      online: false
      min_pairs: 15
      window: 60
      max_pair_dt_s: 0.05
      min_ratio: 0.8
      max_ratio: 4.0
      gate: 0.25
      quantile: 0.5
      one_sided_gate: false
      head_foreshortening: false
      head_min_pairs: 15
      head_quantile: 0.5
      head_min_ratio: 0.2
      head_max_ratio: 3.0
      head_min_shoulder_fraction: 0.0
      foreshortening_margin: 0.15
      foreshortening_pairs: 5
      foreshortening_hold_s: 0.5
      reset_on_lost: true
