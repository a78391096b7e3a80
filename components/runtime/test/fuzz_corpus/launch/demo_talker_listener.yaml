# Demo/test launch file: a JointState test-pattern talker and a listener, each in its own process.
#   alma launch config/launch/demo_talker_listener.yaml
# In another terminal: alma topic list -t; alma topic hz /alma/demo/joint_state; alma component list
processes:
  - name: talker_process
    components:
      - name: talker
        type: demo_talker
        params: {rate_hz: 500, topic: /alma/demo/joint_state, amplitude: 0.5}
  - name: listener_process
    components:
      - name: listener
        type: demo_listener
        params_file: params/demo_listener.yaml
