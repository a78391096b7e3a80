transport: {domain_id: 3, shared_memory: false, interfaces: [127.0.0.1], peers: [127.0.0.1], security: {identity: wbc}}
processes:
  - name: control
    realtime: true
    identity: wbc
    components:
      - {name: talker, type: demo_talker, params: {rate_hz: 100}}
components:
  - {name: monitor, type: demo_listener, params: {min_rate_hz: 1}}
