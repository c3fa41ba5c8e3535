# Fuzz targets. With VANTAGE_FUZZ (clang) they are libFuzzer binaries; otherwise each is linked
# with a replay runner and its corpus runs as a plain test in every build.
set(VANTAGE_SHARED_MODELS "${PROJECT_SOURCE_DIR}/../shared/models")
foreach(target gltf glb obj stl ply off 3mf)
  if(VANTAGE_FUZZ)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE vantage_engine)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(replay_${target} fuzz_${target}.cpp replay_main.cpp)
    target_link_libraries(replay_${target} PRIVATE vantage_engine)
    add_test(NAME fuzz_corpus_${target}
             COMMAND replay_${target} --ext .${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target} ${VANTAGE_SHARED_MODELS})
  endif()
endforeach()

# engine/image's PNG and JPEG decoding (libpng and libjpeg-turbo behind our setjmp guards).
if(VANTAGE_FUZZ)
  add_executable(fuzz_image fuzz_image.cpp)
  target_link_libraries(fuzz_image PRIVATE vantage_engine)
  target_link_options(fuzz_image PRIVATE -fsanitize=fuzzer)
else()
  add_executable(replay_image fuzz_image.cpp replay_main.cpp)
  target_link_libraries(replay_image PRIVATE vantage_engine)
  add_test(NAME fuzz_corpus_image COMMAND replay_image ${CMAKE_CURRENT_SOURCE_DIR}/corpus/image)
endif()

# The request parsing of api/ (options, multipart parts into an upload, the load behind it).
if(TARGET vantage_api)
  if(VANTAGE_FUZZ)
    add_executable(fuzz_request fuzz_request.cpp)
    target_link_libraries(fuzz_request PRIVATE vantage_api vantage_engine)
    target_link_options(fuzz_request PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(replay_request fuzz_request.cpp replay_main.cpp)
    target_link_libraries(replay_request PRIVATE vantage_api vantage_engine)
    add_test(NAME fuzz_corpus_request COMMAND replay_request --ext .request ${CMAKE_CURRENT_SOURCE_DIR}/corpus/request)
  endif()
endif()

# The HTTP layer: raw bytes of one connection through the connection loop, cpp-httplib's parser
# and the service's routes (server/http, built in the fuzz and sanitizer builds too).
if(TARGET vantage_http)
  if(VANTAGE_FUZZ)
    add_executable(fuzz_http fuzz_http.cpp)
    target_link_libraries(fuzz_http PRIVATE vantage_http spdlog::spdlog)
    target_link_options(fuzz_http PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(replay_http fuzz_http.cpp replay_main.cpp)
    target_link_libraries(replay_http PRIVATE vantage_http spdlog::spdlog)
    add_test(NAME fuzz_corpus_http COMMAND replay_http --ext .http ${CMAKE_CURRENT_SOURCE_DIR}/corpus/http)
  endif()
endif()
