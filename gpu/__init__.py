"""The executions that run PLOC on parallel hardware (a layer of docs/design.md): `cuda/` (CCCL; its
portable part is also the native CPU build) and `gl/` (GLSL 4.3 compute). They import only the
specification and the data model (ploc.reference.spec); the registry finds them by name."""
