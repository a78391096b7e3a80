# Multi-host: the robot's components reachable by an operator machine on the robot network (docs/deploy.md
# "Multi-host DDS"). The default (no transport.interfaces) stays loopback-only. Replace the addresses:
#   robot onboard computer 192.168.10.2 (eth0), operator laptop 192.168.10.50.
# The operator machine uses the same file with its own interface and the robot as peer, or
#   ALMA_DOMAIN_ID=0 alma topic list   with a launch/transport of its own (see operator_side.launch.yaml).
transport:
  domain_id: 0
  interfaces: [192.168.10.2]        # names (eth0) or IPv4 addresses; 127.0.0.1 is always included
  peers: [192.168.10.50]            # unicast discovery peers (no multicast is ever used)
  max_participants_per_host: 32
  # security: {dir: /etc/alma/security}   # recommended on a shared network (docs/security.md)
processes:
  - name: monitor
    components:
      - {name: talker, type: demo_talker, params: {rate_hz: 100, topic: /alma/demo/joint_state}}
