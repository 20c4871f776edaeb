"""Execution and monitoring: the cooperation loop of Figure 5, the robot contract, the simulator."""
