# Launch file: the simulator and the joint driver (backend: sim) composed in one process (docs/sim.md).
#   alma launch config/worlds/sim_door.launch.yaml
# Relative paths in the parameters resolve against the current directory, then this file's directory.
processes:
  - name: sim
    components:
      - {name: sim, type: sim, params: {world: alma_c_door.yaml, mode: realtime}}
      - {name: joint_driver, type: joint_driver, params: {backend: sim, urdf: ../robot/alma_c.urdf}}
