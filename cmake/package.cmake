# Debian packages by CPack (cpack -G DEB in the build folder; scripts/package):
#   parex      the programs, the shared libraries, the configs (/usr/share/parex/configs)
#   parex-dev  the headers and the CMake package, for robot programs built against parex
# Two packages, as Debian does it: a machine that only runs a fleet needs none of the -dev
# packages of Fast DDS, Cyclone DDS and Eigen that building against the headers needs.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME parex)
set(CPACK_PACKAGE_VENDOR "parex")
set(CPACK_PACKAGE_CONTACT "parex maintainers <parex@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "executes PDDL temporal plans on robot fleets over DDS")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime development)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)            # parex_0.3.0_amd64.deb, parex-dev_0.3.0_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://github.com/parex")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME parex)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SHLIBDEPS ON)     # Depends: computed by dpkg-shlibdeps
# Not libraries the programs link, but programs they run: keys (openssl), the Fast DDS discovery
# server of the deployment guide (fastdds-tools), and the Python the module `parex` is built for
# (lib/python3/dist-packages/parex).
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS "openssl, fastdds-tools, python3 (>= 3.11~), python3 (<< 3.12)")
set(CPACK_DEBIAN_RUNTIME_DESCRIPTION "executes PDDL temporal plans on robot fleets over DDS
 parex turns a PDDL temporal plan into a causal graph and a behaviour tree, and dispatches every
 action over Fast DDS or Cyclone DDS to the robot agent that wins a bid for it, as early as the
 plan's causal order allows. Programs: parex-executor, parex-agent, parex-ctl, parex-spy,
 parex-plan, parex-keys, parex-bench; the Python module parex (robot agents,
 the daemon's client, the plan tools).")
set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_NAME parex-dev)
set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_SECTION libdevel)
# find_package(parex) finds these (parexConfig.cmake's find_dependency), and the public headers
# include Eigen's and fmt's.
set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_DEPENDS "parex (= ${PROJECT_VERSION}), libeigen3-dev, libfmt-dev, cmake, g++")
set(CPACK_DEBIAN_DEVELOPMENT_DESCRIPTION "parex: headers and CMake package for robot programs
 find_package(parex CONFIG) gives parex::agents (an agent and the Performer a robot program
 subclasses), parex::client (the client library of a serving executor), parex::bus and
 parex::core (PDDL, planning graph, behaviour trees).")
include(CPack)
