"""The algorithms of the paper, free of files, devices and terminal.

trajectory  keypoints, segment waypoints W_i, nearest waypoint j* (Eq. 6), error eps_t (Eq. 7)
exploration random actions in [-l, l]^C and the density-chosen action (Eqs. 4-5)
model       dataset D and the GP models Gamma, Gamma^-1, with a fast posterior-mean path
mpc         Alg. 3 (sampling MPC over the two models)
loop        Alg. 1 and Alg. 2 over any Plant, emitting records to a sink
"""
