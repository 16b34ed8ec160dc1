add_executable(cradle_mode_table mode_table.cc)
target_link_libraries(cradle_mode_table PRIVATE cradle::cradle)
target_compile_options(cradle_mode_table PRIVATE ${CRADLE_WARNINGS})
