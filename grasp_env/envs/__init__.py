"""Gymnasium grasp environments (``grasp.GraspCylinderEnv``, ``grasp.GraspPyramidEnv``) and the
one-job modules they are composed of (docs/environments.md, "Code layout")."""
