# Unit tests of adapters/dds: in-process writer -> reader on loopback for each type, QoS
# (late joiners), bounded strings, TAI from UTC across a leap second, JSON at the CLI edge.
startrack_add_test(NAME dds_unit_test LABEL unit TIMEOUT 60
  SOURCES bounded_string_test.cpp timestamp_test.cpp json_test.cpp loopback_test.cpp
          qos_test.cpp
  LIBS startrack_dds)
