# Demo/test launch file: talker and two listeners composed in one process, plus a listener in its own process.
processes:
  - name: pipeline
    components:
      - {name: talker, type: demo_talker, params: {rate_hz: 1000}}
      - {name: listener_local, type: demo_listener}
components:
  - {name: listener_remote, type: demo_listener, params: {min_rate_hz: 100, warmup_s: 5}}
