# cmake -DSCDOC=... -DSOURCE=page.scd -DOUTPUT=page.gz -P scdoc.cmake
# scdoc reads stdin and writes stdout; Debian wants the page gzipped with
# no name or time in the header (gzip -n), so the package is reproducible.
execute_process(COMMAND ${SCDOC} INPUT_FILE ${SOURCE} OUTPUT_FILE ${OUTPUT}.roff RESULT_VARIABLE failed)
if(failed)
  message(FATAL_ERROR "scdoc ${SOURCE}: failed")
endif()
execute_process(COMMAND gzip -9nc ${OUTPUT}.roff OUTPUT_FILE ${OUTPUT} RESULT_VARIABLE failed)
if(failed)
  message(FATAL_ERROR "gzip ${OUTPUT}: failed")
endif()
file(REMOVE ${OUTPUT}.roff)
