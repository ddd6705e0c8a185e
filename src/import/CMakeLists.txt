# URDF import (pvsim import-urdf): the only stage that reads URDF and meshes.
pvsim_stage(import DEPS pvsim_world urdfdom::urdfdom_model urdfdom::urdfdom_world assimp::assimp)
