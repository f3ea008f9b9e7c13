# Benchmarks for pickplace::motion (pickplace_add_benchmark calls).
# Kinematics kernels and the IK comparison with KDL; see benchmarks/README.md.
set(kinematics_sources kinematics_benchmark.cc)
if(orocos_kdl_FOUND)
  list(APPEND kinematics_sources kdl_ik_benchmark.cc)
else()
  message(STATUS "KDL (liborocos-kdl-dev) not found: kinematics_benchmark runs without the KDL comparison")
endif()
pickplace_add_benchmark(NAME kinematics_benchmark SOURCES ${kinematics_sources}
  DEPS pickplace::motion benchmark::benchmark Ceres::ceres)
if(orocos_kdl_FOUND)
  target_include_directories(kinematics_benchmark SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(kinematics_benchmark PRIVATE ${orocos_kdl_LIBRARIES})
endif()
# Planning in the lab cell against OMPL's defaults, RRT*, NLopt; see benchmarks/README.md.
pickplace_add_benchmark(NAME planning_benchmark SOURCES planning_benchmark.cc
  DEPS pickplace::motion pickplace::ompl benchmark::benchmark fcl)
