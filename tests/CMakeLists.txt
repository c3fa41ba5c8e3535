if(NOT VANTAGE_FUZZ)
  add_subdirectory(engine)
endif()
add_subdirectory(fuzz)
