# Parameters of the demo listener (see `alma component types -p`).
topic: /alma/demo/joint_state
min_rate_hz: 50      # step error if fewer samples arrive (after warm-up)
warmup_s: 5
