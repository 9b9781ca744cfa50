"""Test problems shipped with the package (importable by users, the test suite, benchmarks and notebooks).

    smooth          InvertedPendulum, CartPole, Acrobot, Quadrotor (spec §6.1, §6.3-§6.5)
    contacts        PlanarPusherSlipping, PendulumSoftWalls, VBPExample (spec §6.2, §6.8, §6.11)
    collisions      CarParking, PushingObstacles, PushingMinTime (spec §6.6, §6.7, §6.9)
    learned_models  BeltDriveSubtask1/2, NeuralPendulum, MazeGP (spec §6.12-§6.14)
    mpcc_problems   MPCC test problems with known optima (MacMPEC and closed forms)
    ocps            pendulum_ocp, vbp_ocp, double_integrator: problems stated with the OCP verbs
    chain           chain_ocp: the chain of masses (Wirsching et al.), n masses, 4n + 2 states
    chain           chain_ocp: the chain of masses (Wirsching et al.), n masses, 4n + 2 states

Each ``*_REFERENCE`` holds the reference's results; the example scripts under ``examples/`` solve them.
"""
