# Discovery Server (networks without multicast, or many participants): every participant is a client of a Fast DDS
# discovery server instead of probing peers. Start the server first (fastdds-tools):
#   fastdds discovery -i 0 -l 192.168.10.2 -p 11811
# then launch with transport.discovery_server (or ALMA_DISCOVERY_SERVER=192.168.10.2:11811 for any alma command).
# Several servers: "IP:port;IP:port" (server i = `fastdds discovery -i i`). docs/deploy.md "Multi-host DDS".
transport:
  domain_id: 0
  interfaces: [192.168.10.2]
  discovery_server: "192.168.10.2:11811"
processes:
  - name: monitor
    components:
      - {name: talker, type: demo_talker, params: {rate_hz: 100, topic: /alma/demo/joint_state}}
