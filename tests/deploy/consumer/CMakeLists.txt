# A downstream project: finds the installed alma package and links its message and model libraries.
cmake_minimum_required(VERSION 3.25)
project(alma_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(alma 0.1 REQUIRED)
add_executable(alma_consumer main.cpp)
target_link_libraries(alma_consumer PRIVATE alma::model alma::msgs)
target_compile_definitions(alma_consumer PRIVATE ALMA_URDF="${alma_DATA_DIR}/config/robot/alma_c.urdf")
