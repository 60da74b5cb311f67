# ctest Install.ShippedScenario: the binary installed under PREFIX (test Install.Prefix), run from
# another directory (WORK), finds its data under PREFIX/share/satdem, not in the source tree, and
# checks a shipped scenario.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(bin ${PREFIX}/bin/satdem)
set(data ${PREFIX}/share/satdem)
foreach(f validation/targets.toml params/r30a7.toml scenarios/triaxial.toml scenarios/impact_slab.toml
          scripts/plot_campaign.py scripts/plot_impact_study.py)
  if(NOT EXISTS ${data}/${f})
    message(FATAL_ERROR "not installed: ${data}/${f}")
  endif()
endforeach()
execute_process(COMMAND ${bin} check ${data}/scenarios/triaxial.toml WORKING_DIRECTORY ${WORK}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "satdem check of the installed triaxial.toml: status ${rc}\n${out}${err}")
endif()
# the defaults of the commands that read data name the installed copies
foreach(cmd reproduce calibrate impact-study)
  execute_process(COMMAND ${bin} ${cmd} --help WORKING_DIRECTORY ${WORK} RESULT_VARIABLE rc OUTPUT_VARIABLE out)
  string(FIND "${out}" "${data}/validation/targets.toml" at)
  if(NOT rc EQUAL 0 OR at LESS 0)
    message(FATAL_ERROR "satdem ${cmd} --help (status ${rc}) does not default to ${data}/validation/targets.toml:\n${out}")
  endif()
endforeach()
# SATDEM_DATA_DIR overrides it
set(ENV{SATDEM_DATA_DIR} ${WORK}/elsewhere)
execute_process(COMMAND ${bin} reproduce --help WORKING_DIRECTORY ${WORK} OUTPUT_VARIABLE out)
string(FIND "${out}" "${WORK}/elsewhere/validation/targets.toml" at)
if(at LESS 0)
  message(FATAL_ERROR "SATDEM_DATA_DIR is not used by satdem reproduce:\n${out}")
endif()
message(STATUS "installed binary: ok")
