# The operator machine's side of operator_network.launch.yaml: its own interface, the robot as peer.
transport:
  domain_id: 0
  interfaces: [192.168.10.50]
  peers: [192.168.10.2]
processes:
  - name: operator
    components:
      - {name: listener, type: demo_listener, params: {topic: /alma/demo/joint_state}}
