# Installs the tests' MCAP reader (package.json, package-lock.json, read.js) into DEST with `npm ci`: exactly the
# versions of the lock file, from the npm registry. Skips npm when DEST already holds this lock file's install.
# cmake -DSRC=tests/tools/mcap-reader -DDEST=<build>/tests/tools/mcap-reader -P install.cmake
foreach(f package.json package-lock.json read.js)
  configure_file(${SRC}/${f} ${DEST}/${f} COPYONLY)
endforeach()
find_program(NODE node)
if(NOT NODE)
  message(FATAL_ERROR "node not found: tools/dev deps installs nodejs and npm")
endif()
file(SHA256 ${SRC}/package-lock.json lock_hash)
set(stamp ${DEST}/node_modules/.ev4wd-lock-sha256)
if(EXISTS ${stamp})
  file(READ ${stamp} installed_hash)
  if(installed_hash STREQUAL lock_hash)
    return()
  endif()
endif()
find_program(NPM npm)
if(NOT NPM)
  message(FATAL_ERROR "npm not found: tools/dev deps installs nodejs and npm")
endif()
file(REMOVE ${DEST}/UNREACHABLE)
execute_process(COMMAND ${NPM} ci --no-audit --no-fund --ignore-scripts WORKING_DIRECTORY ${DEST} RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  # A registry this machine cannot reach (no route, no name, a TLS chain it does not trust) is not the project's
  # failure: the reader's tests are skipped with the reason (UNREACHABLE, read by test_mcap), loudly. Any other
  # npm failure (a lock file that does not install, a package gone) fails the fixture and every test that needs it.
  string(REGEX MATCH "(ENOTFOUND|EAI_AGAIN|ECONNREFUSED|ECONNRESET|ETIMEDOUT|ENETUNREACH|SELF_SIGNED_CERT_IN_CHAIN|UNABLE_TO_GET_ISSUER_CERT_LOCALLY|UNABLE_TO_VERIFY_LEAF_SIGNATURE|CERT_HAS_EXPIRED|DEPTH_ZERO_SELF_SIGNED_CERT)" why "${out}${err}")
  if(why)
    file(WRITE ${DEST}/UNREACHABLE "the npm registry cannot be reached from this machine (npm: ${why})")
    message(FATAL_ERROR "ev4wd-skip: the npm registry cannot be reached from this machine (npm: ${why}): the tests "
                        "that read MCAP files with Foxglove's libraries are skipped")
  endif()
  message(FATAL_ERROR "npm ci in ${DEST} failed (${rc})")
endif()
file(WRITE ${stamp} ${lock_hash})
