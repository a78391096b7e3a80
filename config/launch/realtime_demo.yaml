# Real-time execution demo (docs/deploy.md "Real-time execution"): the control process steps its components in ONE
# SCHED_FIFO thread (priority 80, memory locked, in launch order, each at its own rate); the monitoring process
# runs at a lower SCHED_FIFO priority. Without privileges both print a warning and run normally.
#   alma launch config/launch/realtime_demo.yaml --duration 5; alma component list
# On the robot the control process holds estimator -> wbc -> joint_driver, the other one planner and recorder.
processes:
  - name: control
    realtime: {priority: 80, lock_memory: true, one_thread: true}
    components:
      - {name: talker, type: demo_talker, params: {rate_hz: 1000, topic: /alma/demo/joint_state}}
      - {name: listener, type: demo_listener, params: {topic: /alma/demo/joint_state, min_rate_hz: 200, warmup_s: 2}}
  - name: monitor
    realtime: {priority: 20}
    components:
      - {name: monitor, type: demo_listener, params: {topic: /alma/demo/joint_state, min_rate_hz: 200, warmup_s: 3}}
