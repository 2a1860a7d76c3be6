# Runs fastddsgen on one IDL file and keeps only the files generated for that IDL.
# fastddsgen 2.3 also regenerates every included IDL next to the output; those copies would
# define each included type twice, so they are dropped (the included IDL is generated on its own).
# Inputs: FASTDDSGEN, IDL_ROOT, IDL_REL (e.g. std_msgs/msg/Header.idl), OUT_ROOT.
get_filename_component(rel_dir "${IDL_REL}" DIRECTORY)
get_filename_component(name "${IDL_REL}" NAME_WE)
set(tmp "${OUT_ROOT}/.tmp/${rel_dir}/${name}")
file(REMOVE_RECURSE "${tmp}")
file(MAKE_DIRECTORY "${tmp}" "${OUT_ROOT}/${rel_dir}")
execute_process(
  COMMAND "${FASTDDSGEN}" -typeros2 -typeobject -replace -I "${IDL_ROOT}" -d "${tmp}" "${IDL_REL}"
  WORKING_DIRECTORY "${IDL_ROOT}"
  RESULT_VARIABLE rc
  OUTPUT_VARIABLE out
  ERROR_VARIABLE out)
if(NOT rc EQUAL 0 OR out MATCHES "ERROR")
  message(FATAL_ERROR "fastddsgen failed on ${IDL_REL}:\n${out}")
endif()
foreach(suffix .h .cxx PubSubTypes.h PubSubTypes.cxx TypeObject.h TypeObject.cxx)
  file(COPY_FILE "${tmp}/${name}${suffix}" "${OUT_ROOT}/${rel_dir}/${name}${suffix}" ONLY_IF_DIFFERENT)
endforeach()
file(REMOVE_RECURSE "${tmp}")
