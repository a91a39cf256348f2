# A consumer project of the installed pdeanim (tests/install/check.sh configures it with
# CMAKE_PREFIX_PATH at the install prefix).
cmake_minimum_required(VERSION 3.18)
project(pdeanim_consumer C)
find_package(pdeanim 0.1 REQUIRED)
add_executable(consumer_shared consumer.c)
target_link_libraries(consumer_shared PRIVATE pdeanim::pdeanim)
add_executable(consumer_static consumer.c)
target_link_libraries(consumer_static PRIVATE pdeanim::pdeanim_static)
