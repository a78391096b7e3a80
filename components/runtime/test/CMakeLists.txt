alma_add_gtest(runtime_params_test SOURCES params_test.cpp LIBS alma_runtime TIMEOUT 120)
alma_add_gtest(runtime_topic_name_test SOURCES topic_name_test.cpp LIBS alma_runtime TIMEOUT 60)
alma_add_gtest(runtime_transport_test SOURCES transport_test.cpp LIBS alma_runtime_testing TIMEOUT 300)
alma_add_gtest(runtime_pubsub_test SOURCES pubsub_test.cpp LIBS alma_runtime_testing TIMEOUT 300)
alma_add_gtest(runtime_lifecycle_test SOURCES lifecycle_test.cpp LIBS alma_runtime_testing TIMEOUT 300)
alma_add_gtest(runtime_docs_example_test SOURCES docs_example_test.cpp LIBS alma_runtime_testing TIMEOUT 300)
alma_add_gtest(runtime_allocation_test SOURCES allocation_test.cpp LIBS alma_runtime_testing TIMEOUT 300)
alma_add_gtest(runtime_launch_test SOURCES launch_test.cpp LIBS alma_runtime_testing TIMEOUT 600)
# The process tests run the `alma` executable.
add_dependencies(runtime_launch_test alma)
add_dependencies(runtime_pubsub_test alma)  # the stalled-reader test runs `alma topic echo`
