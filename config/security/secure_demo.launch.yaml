# The talker/listener demo with DDS Security on (docs/security.md). First generate the keys next to this file:
#   alma security init --out config/security/alma_security
#   alma launch config/security/secure_demo.launch.yaml --duration 10
# The listener stops the launch with an error if fewer than 50 samples/s arrive after its warm-up.
transport:
  security: {dir: alma_security}     # relative to this file
processes:
  - name: talker_process
    identity: operator
    components:
      - {name: talker, type: demo_talker, params: {rate_hz: 500, topic: /alma/demo/joint_state}}
  - name: listener_process
    identity: recorder
    components:
      - {name: listener, type: demo_listener, params: {topic: /alma/demo/joint_state, min_rate_hz: 50, warmup_s: 4}}
