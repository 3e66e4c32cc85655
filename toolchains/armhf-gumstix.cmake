# Cross-building for the Gumstix Overo Fire (TI OMAP3530, Cortex-A8 + NEON,
# armhf userland) with Debian's arm-linux-gnueabihf-g++ and a sysroot made by
# scripts/make-sysroot. Tests run under qemu-arm through ctest.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR armv7l)
set(CMAKE_LIBRARY_ARCHITECTURE arm-linux-gnueabihf)

set(CMAKE_C_COMPILER arm-linux-gnueabihf-gcc)
set(CMAKE_CXX_COMPILER arm-linux-gnueabihf-g++)
set(CMAKE_C_FLAGS_INIT "-mcpu=cortex-a8 -mfpu=neon -mfloat-abi=hard")
set(CMAKE_CXX_FLAGS_INIT "-mcpu=cortex-a8 -mfpu=neon -mfloat-abi=hard")

if(NOT CORVID_SYSROOT)
  set(CORVID_SYSROOT "${CMAKE_CURRENT_LIST_DIR}/../build/sysroot-armhf")
endif()
# The real path: build/sysroot-armhf links into the cache shared by every
# clone (scripts/make-sysroot), and the same path on every clone's compile
# lines lets the compiler cache hit across them.
get_filename_component(CORVID_SYSROOT "${CORVID_SYSROOT}" REALPATH)
set(CORVID_SYSROOT "${CORVID_SYSROOT}" CACHE PATH "armhf sysroot (scripts/make-sysroot)")
# The toolchain file is read again for every try_compile project.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES CORVID_SYSROOT)

# libc and libstdc++ come with the cross compiler; everything else is in the
# sysroot. The sysroot is not passed as --sysroot because it holds no libc.
set(CORVID_CROSS_LIBC /usr/arm-linux-gnueabihf)
set(CMAKE_FIND_ROOT_PATH "${CORVID_SYSROOT}" "${CORVID_CROSS_LIBC}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# Debian puts some libraries in lib/ and some in usr/lib/ (not merged in a
# dpkg -x tree): the linker needs both to resolve indirect dependencies.
set(_corvid_libdirs
  "${CORVID_SYSROOT}/lib/arm-linux-gnueabihf"
  "${CORVID_SYSROOT}/usr/lib/arm-linux-gnueabihf")
foreach(_dir IN LISTS _corvid_libdirs)
  string(APPEND CMAKE_EXE_LINKER_FLAGS_INIT " -Wl,-rpath-link,${_dir}")
  string(APPEND CMAKE_SHARED_LINKER_FLAGS_INIT " -Wl,-rpath-link,${_dir}")
endforeach()

set(ENV{PKG_CONFIG_SYSROOT_DIR} "${CORVID_SYSROOT}")
set(ENV{PKG_CONFIG_LIBDIR}
  "${CORVID_SYSROOT}/usr/lib/arm-linux-gnueabihf/pkgconfig:${CORVID_SYSROOT}/usr/share/pkgconfig")

list(JOIN _corvid_libdirs ":" _corvid_ld_path)
set(CMAKE_CROSSCOMPILING_EMULATOR
  qemu-arm -L ${CORVID_CROSS_LIBC} -E LD_LIBRARY_PATH=${_corvid_ld_path})

# Debian's multiarch headers (openssl's opensslconf.h, for the dashboard's
# cpp-httplib) live below the architecture's own include directory, which
# a cross compiler without --sysroot does not search.
set(CMAKE_C_STANDARD_INCLUDE_DIRECTORIES "${CORVID_SYSROOT}/usr/include/arm-linux-gnueabihf")
set(CMAKE_CXX_STANDARD_INCLUDE_DIRECTORIES "${CORVID_SYSROOT}/usr/include/arm-linux-gnueabihf")
