<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS configuration TEMPLATE for a farm on a LAN (docs/deploy.md).
     Copy it, then edit the three marked places:
       1. the domain id (every host of one farm uses the same id; another farm
          on the same network uses another id, 0..230),
       2. the network interface (name or address of the LAN interface),
       3. one <Peer> per host of the farm, your own host included.
     Unicast only: no multicast leaves the hosts. Use with
       export CYCLONEDDS_URI=file:///etc/cafarm/lan.xml
     Ports used (domain d, participant index i): 7410+250d+2i and 7411+250d+2i (UDP).
     DDS Security is not in this file: every cafarm process on the LAN names its
     identity with --security DIR (deploy/security/make-certs.sh), as the systemd
     unit, deploy/launch-hosts.sh and the Slurm script do by default; --security
     none runs unsecured, with a warning, for a trusted lab network only
     (docs/deploy.md, section 5). -->
<CycloneDDS>
  <Domain id="17">                                        <!-- 1. domain id -->
    <General>
      <Interfaces>
        <NetworkInterface name="eth0"/>                   <!-- 2. LAN interface -->
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- At least the number of cafarm processes per host (workers + coordinator). -->
      <MaxAutoParticipantIndex>64</MaxAutoParticipantIndex>
      <Peers>                                             <!-- 3. every host -->
        <Peer address="192.168.1.10"/>
        <Peer address="192.168.1.11"/>
        <Peer address="192.168.1.12"/>
      </Peers>
      <!-- A crashed host is forgotten after this long (workers' own liveliness
           lease, --liveliness, is what re-issues their jobs: 1 s by default). -->
      <LeaseDuration>10s</LeaseDuration>
    </Discovery>
  </Domain>
</CycloneDDS>
