# ALMA C standing in the simulator with the estimator next to it (run from the repository root, together with
# build/bin/estimator_sim_compare, which holds the pose and compares /alma/robot_state with the truth).
processes:
  - name: sim
    components:
      - {name: sim, type: sim, params: {world: config/worlds/alma_c_stand.yaml, mode: realtime}}
      - {name: joint_driver, type: joint_driver, params: {backend: sim, urdf: config/robot/alma_c.urdf}}
  - name: est
    components:
      - {name: estimator, type: estimator, params: {rate_hz: 1000, contact_source: force, convergence_updates: 20}}
