<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS 2.14 profile: a larger shared-memory transport (hilare.recording.recorder,
  FASTDDS_PROFILE). Loaded through FASTRTPS_DEFAULT_PROFILES_FILE, set in a process before its
  first participant is created (hilare record does it for the recorder); rmw_fastrtps takes the
  default participant profile and only adds its discovery settings on top.

  Why: on one host samples go over the shared-memory transport. The writer copies each one into
  its participant's segment (default 512 KiB) and pushes a descriptor into the reader
  participant's listening port (default 512 descriptors). At five times the suite's traffic
  (~6000 messages/s) either fills in about 0.1 s when the reader's process does not run; then
  samples are dropped, and a reliable keep-last-1 poster writer cannot resend what its history
  no longer holds. The reader needs the port (the recorder loads this profile) and the writers
  need the segment (the processes it records should load it too):
  scripts/bench_recorder.py with stall-test measures both. 16384 descriptors are ~2.7 s of that
  traffic (20 bytes each); 8 MiB are several seconds of it. UDPv4 stays for discovery and for
  peers on other hosts, as with the builtin transports.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>hilare_shm</transport_id>
        <type>SHM</type>
        <segment_size>8388608</segment_size>
        <port_queue_capacity>16384</port_queue_capacity>
        <healthy_check_timeout_ms>1000</healthy_check_timeout_ms>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>hilare_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="hilare_shm" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>hilare_shm</transport_id>
          <transport_id>hilare_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
