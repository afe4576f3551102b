this is not a URDF <robot
