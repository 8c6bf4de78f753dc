//! Manipulators from URDF: rigid-body algorithms (CRBA, RNEA) over kinematic trees.
