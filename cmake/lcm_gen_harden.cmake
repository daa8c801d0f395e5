# cmake -DDIR=<lcmtypes include dir> -P lcm_gen_harden.cmake
#
# Run on lcm-gen's C++ output (cmake/BackdriveLcmTypes.cmake). LCM 1.3's
# generated decoders take two length fields on trust: a string's length (0 or
# less makes `length - 1` a huge size, INT32_MIN a signed overflow) and a
# variable array's element count (a negative or huge count reaches
# std::vector::resize). Both come from anyone on the bus or in a damaged log.
# This adds, in every decoder, the check LCM leaves out: a string length in
# 1..bytes left, an array count in 0..bytes left (every element takes at least
# one byte). A message that fails it decodes as an error (-1), as any other
# damage does. tests/unit/test_log_reader.cpp (LcmDecoders.*) checks that the
# patch holds.
file(GLOB _headers ${DIR}/backdrive_lcm/*.hpp)
foreach(h ${_headers})
  file(READ ${h} t)
  set(before "${t}")
  string(REGEX REPLACE "if\\(__([A-Za-z0-9_]+)_len__ > maxlen - pos\\) return -1;"
         "if(__\\1_len__ <= 0 || __\\1_len__ > maxlen - pos) return -1;  /* backdrive: lcm_gen_harden */" t "${t}")
  string(REGEX REPLACE "([ ]*)this->([A-Za-z0-9_]+)\\.resize\\(this->([A-Za-z0-9_]+)\\);"
         "\\1if(this->\\3 < 0 || this->\\3 > maxlen - pos) return -1;  /* backdrive: lcm_gen_harden */\n\\1this->\\2.resize(this->\\3);"
         t "${t}")
  if(NOT t STREQUAL before)
    file(WRITE ${h} "${t}")
  endif()
endforeach()
