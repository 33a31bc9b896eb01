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
      yaw:
        kp: 0.8
        ki: 0.0
        kd: 0.04
        derivative_tau_s: 0.1
        integral_limit: 1.0
        deadzone: 0.001
        sign: 1.0
      pitch:
        kp: 0.7
        ki: 0.0
        kd: 0.21
        derivative_tau_s: 0.1
        integral_limit: 1.0
        deadzone: 0.0001
        sign: -1.0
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
      search:
        behaviour: pulsed_yaw
        yaw: 0.2
        on_s: 1.0
        off_s: 1.1
        on_ticks: 10
        off_ticks: 11
        restart_on_entry: true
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
      gate_scale: 2.0
      velocity_gain: 0.5
