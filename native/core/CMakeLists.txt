file(GLOB POLYPIPE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(polypipe_core STATIC ${POLYPIPE_CORE_SOURCES})
target_include_directories(polypipe_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(polypipe_core
  PUBLIC Eigen3::Eigen
  PRIVATE OpenMeshCore CGAL::CGAL nlohmann_json::nlohmann_json TBB::tbb SuiteSparse::KLU METIS::METIS LBFGSpp::LBFGSpp ${CMAKE_DL_LIBS})
target_compile_options(polypipe_core PRIVATE -Wall -Wextra)
