# SPDX-License-Identifier: GPL-3.0-or-later
# tessera-gen: exact test shapes with known symmetry groups and large instanced scenes with
# ground truth (see tsr_gen.h). A static library for the tests and benchmarks, and a CLI.
set(TSR_GEN_SOURCES
  mesh.c hull.c polyhedra.c revolution.c propeller.c remesh.c assemblies.c catalog.c scene.c hierarchy.c cad_part.c catalogue_solids.c gltf_instanced.c cad_shapes.c)
list(TRANSFORM TSR_GEN_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)

add_library(tessera_gen STATIC ${TSR_GEN_SOURCES})
target_include_directories(tessera_gen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  PRIVATE ${TESSERA_HOST_INCLUDE_DIRS})
# tessera_core provides tsr_write_ply, the atomic output files and tsr_error_set.
target_link_libraries(tessera_gen PUBLIC tessera_core m)

add_executable(tessera-gen ${CMAKE_CURRENT_SOURCE_DIR}/gen_main.c)
target_include_directories(tessera-gen PRIVATE ${TESSERA_HOST_INCLUDE_DIRS})
target_link_libraries(tessera-gen PRIVATE tessera_gen)
