# Bash completion, one file per program, where bash-completion looks them
# up by the command's name.
foreach(program corvidctl srf02-tool corvid-train corvid-log)
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/${program} DESTINATION share/bash-completion/completions)
endforeach()
