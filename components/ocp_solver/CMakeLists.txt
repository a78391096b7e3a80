# alma_ocp_solver: constrained SLQ / iLQR for the optimal control problem (2.1). Eigen + std threads only.
alma_add_library(alma_ocp_solver
  SOURCES src/slq_solver.cpp src/worker_pool.cpp src/lq_problem.cpp
  PUBLIC_LIBS Eigen3::Eigen
  PRIVATE_LIBS Threads::Threads)

alma_add_cli_sources(SOURCES cli/bench_lq.cpp LIBS alma_ocp_solver nlohmann_json::nlohmann_json)

if(ALMA_BUILD_TESTS)
  alma_add_gtest(ocp_solver_lq_test SOURCES test/lq_kkt_test.cpp LIBS alma_ocp_solver LABELS ocp_solver)
  alma_add_gtest(ocp_solver_robustness_test SOURCES test/robustness_test.cpp LIBS alma_ocp_solver LABELS ocp_solver)
  alma_add_gtest(ocp_solver_allocation_test SOURCES test/allocation_test.cpp LIBS alma_ocp_solver alma_test_allocation LABELS ocp_solver)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(ALMA_IPOPT QUIET IMPORTED_TARGET ipopt)
  endif()
  if(ALMA_IPOPT_FOUND)
    alma_add_gtest(ocp_solver_ipopt_test SOURCES test/ipopt_test.cpp LIBS alma_ocp_solver PkgConfig::ALMA_IPOPT
      LABELS ocp_solver)
  else()
    message(WARNING "ocp_solver: Ipopt (pkg-config ipopt, coinor-libipopt-dev) not found: ocp_solver_ipopt_test skipped")
  endif()
endif()
