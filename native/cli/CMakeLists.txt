add_executable(polypipe main.cpp)
target_link_libraries(polypipe PRIVATE polypipe_core nlohmann_json::nlohmann_json)
install(TARGETS polypipe RUNTIME DESTINATION bin)
