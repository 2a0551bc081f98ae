# engine/: pure computation. One static library per folder; utcell_engine is all of them.
# core/ (errors, preconditions, number formatting, parallelism) is below every other one.
utcell_module(utcell_engine_core DIR engine/core)
utcell_module(utcell_engine_geometry DIR engine/geometry DEPS utcell_engine_core Eigen3::Eigen)
utcell_module(utcell_engine_ultrasound DIR engine/ultrasound DEPS utcell_engine_geometry)
utcell_module(utcell_engine_parts DIR engine/parts
              DEPS utcell_engine_geometry utcell_engine_ultrasound)
utcell_module(utcell_engine_planning DIR engine/planning
              DEPS utcell_engine_geometry utcell_engine_parts)
utcell_module(utcell_engine_kinematics DIR engine/kinematics DEPS utcell_engine_geometry)
utcell_module(utcell_engine_welds DIR engine/welds
              DEPS utcell_engine_kinematics utcell_engine_geometry utcell_engine_ultrasound
                   utcell_engine_imaging)
utcell_module(utcell_engine_cell DIR engine/cell
              DEPS utcell_engine_kinematics utcell_engine_planning utcell_engine_parts)
utcell_module(utcell_engine_programs DIR engine/programs
              DEPS utcell_engine_kinematics utcell_engine_geometry)
utcell_module(utcell_engine_imaging DIR engine/imaging
              DEPS utcell_engine_ultrasound utcell_engine_parts utcell_opencv PNG::PNG)

add_library(utcell_engine INTERFACE)
target_link_libraries(utcell_engine INTERFACE
  utcell_engine_core utcell_engine_geometry utcell_engine_ultrasound utcell_engine_parts
  utcell_engine_planning utcell_engine_kinematics utcell_engine_welds
  utcell_engine_cell utcell_engine_imaging utcell_engine_programs)
