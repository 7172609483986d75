"""The arm as a finite-element model: system files, DOF layout, discretisation, the element kernels, assembly of M
and K, the link-axes rotation and the pose/case catalogue.  Imports :mod:`taperarm.core` and
:mod:`taperarm.thesis`."""
