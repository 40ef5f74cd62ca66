"""Geometry on closed triangle surfaces in mm: booleans (manifold3d), collision and distance
queries (python-fcl), rays cast against surfaces, height maps, least-squares fits, and
distance fields and the surfaces extracted from them, with trimesh as the common surface
type.

Conventions, for the whole of vsurgery:
- a signed distance to a closed surface, and any field that describes a solid, is
  positive inside and negative outside (mm): it reads as a depth;
- a rigid transform is a (4, 4) homogeneous matrix acting on points in mm
  (`transforms.RigidTransform`); angles are degrees at every interface.
"""
