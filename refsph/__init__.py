"""refsph: reference NumPy implementation of Dong's virtual-interface contact-angle method for 2D
multiphase SPH (water/air droplets on smooth and rough walls).

Paper: X. Dong, "Droplet morphology simulation with SPH: a simple method of implementing contact angles".
"""
__version__ = "0.1.0"

GAS, LIQUID, WALL = 0, 1, 2   # phase ids used everywhere (state.npz `phase`)
