processes:
  - name: 1bad
    realtime: maybe
    components:
      - {name: t, type: nope, params: {rate_hz: [1, 2]}}
      - {name: t, type: demo_talker, params_file: missing.yaml, params: {}}
