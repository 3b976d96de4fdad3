<?xml version="1.0"?>
<!--
  Parafoil flight-stack MAVLink dialect. Includes common.xml; every project message lives
  in the private id range 52100-52199. Units and frames are in each field's description.
  The Python module links/mavlink/parafoil.py is generated from this file by
  `python -m links.mavlink.generate` (pymavlink's mavgen, pinned version) and committed;
  tests/test_mavlink_dialect.py regenerates it and checks that it matches.
-->
<mavlink>
  <include>common.xml</include>
  <version>3</version>
  <dialect>0</dialect>
  <enums>
    <enum name="PARAFOIL_SUBMODE">
      <description>PGNC submodes (thesis section 2.1), reported as HEARTBEAT custom_mode.</description>
      <entry value="0" name="PARAFOIL_SUBMODE_STANDBY"><description>Waiting for the first valid navigation solution.</description></entry>
      <entry value="1" name="PARAFOIL_SUBMODE_HOMING"><description>Homing: heading to the second waypoint (WP2, the landing point).</description></entry>
      <entry value="2" name="PARAFOIL_SUBMODE_ENEMNG"><description>Energy management: losing height near the landing point.</description></entry>
      <entry value="3" name="PARAFOIL_SUBMODE_TERGUID"><description>Terminal guidance.</description></entry>
      <entry value="4" name="PARAFOIL_SUBMODE_FINAL"><description>Final corrections / final approach on the approach heading.</description></entry>
      <entry value="5" name="PARAFOIL_SUBMODE_FLARE"><description>Flare: full symmetric deflection.</description></entry>
      <entry value="6" name="PARAFOIL_SUBMODE_LANDED"><description>Touchdown detected.</description></entry>
      <entry value="7" name="PARAFOIL_SUBMODE_DEPLOY"><description>Parafoil deployment and trim: neutral lines until the body rates settle.</description></entry>
      <entry value="8" name="PARAFOIL_SUBMODE_WPACQ"><description>Waypoint Acquisition: heading to the first waypoint (WP1), upwind of the landing point.</description></entry>
      <entry value="9" name="PARAFOIL_SUBMODE_LOITER"><description>Loiter: a ground-fixed spiral about WP1, losing height.</description></entry>
    </enum>
    <enum name="WIND_TABLE_RESULT">
      <description>Result of a wind-table upload, in WIND_TABLE_ACK.</description>
      <entry value="0" name="WIND_TABLE_ACCEPTED"><description>Complete and valid: now active.</description></entry>
      <entry value="1" name="WIND_TABLE_ERROR_INVALID"><description>A layer failed validation; the active table stays.</description></entry>
      <entry value="2" name="WIND_TABLE_ERROR_VERSION"><description>Version not newer than the active table.</description></entry>
      <entry value="3" name="WIND_TABLE_ERROR_COUNT"><description>Count is zero or above the onboard limit.</description></entry>
      <entry value="4" name="WIND_TABLE_ERROR_TIMEOUT"><description>The transfer stalled; the active table stays.</description></entry>
      <entry value="5" name="WIND_TABLE_ERROR_BUSY"><description>Another transfer is in progress.</description></entry>
      <entry value="6" name="WIND_TABLE_ERROR_SEQUENCE"><description>An item arrived that was not requested.</description></entry>
    </enum>
    <enum name="PARAFOIL_SIM_FLAGS" bitmask="true">
      <description>Simulator state flags in PARAFOIL_SIM_STATE.</description>
      <entry value="1" name="PARAFOIL_SIM_FLAG_TOUCHDOWN"><description>The vehicle is on the ground.</description></entry>
      <entry value="2" name="PARAFOIL_SIM_FLAG_WINCH_NEUTRAL"><description>No valid line command for the command timeout: winches driven to neutral.</description></entry>
      <entry value="4" name="PARAFOIL_SIM_FLAG_LOCKSTEP"><description>The simulator runs lockstep with the flight software.</description></entry>
    </enum>
    <enum name="PARAFOIL_PLAN_STATUS">
      <description>Class of the terminal-guidance plan in force (thesis section 4.4), in PARAFOIL_GUIDANCE.</description>
      <entry value="0" name="PARAFOIL_PLAN_NONE"><description>No plan yet.</description></entry>
      <entry value="1" name="PARAFOIL_PLAN_OPTIMAL"><description>Optimal: heading rate below psidot_lim1, time ratio and end headings within bounds.</description></entry>
      <entry value="2" name="PARAFOIL_PLAN_SUBOPTIMAL"><description>Sub-optimal: heading rate between psidot_lim1 and psidot_lim2.</description></entry>
      <entry value="3" name="PARAFOIL_PLAN_UNACCEPTABLE"><description>Not acceptable (never put in force; reported for completeness).</description></entry>
      <entry value="4" name="PARAFOIL_PLAN_BACKUP"><description>The Point-to-Target backup plan (section 6.1.2).</description></entry>
    </enum>
    <enum name="PARAFOIL_GUIDANCE_LAW">
      <description>The guidance law whose output PCON tracks, in PARAFOIL_GUIDANCE.</description>
      <entry value="0" name="PARAFOIL_LAW_SIMPLE"><description>The simple law (homing, energy management; every submode with terminal guidance off).</description></entry>
      <entry value="1" name="PARAFOIL_LAW_PLAN"><description>The TERGUID plan in force.</description></entry>
      <entry value="2" name="PARAFOIL_LAW_BACKUP"><description>TERGUID's Point-to-Target backup.</description></entry>
      <entry value="3" name="PARAFOIL_LAW_FINAL_CORRECTIONS"><description>The Final Corrections law.</description></entry>
    </enum>
    <!-- MAV_MODE_PROPERTY, AVAILABLE_MODES and CURRENT_MODE are copied unchanged from MAVLink's
         development.xml (pymavlink 2.4.50's common.xml does not have them yet), so that a
         ground station that knows the standard-modes protocol reads the submodes by name. -->
    <enum name="MAV_MODE_PROPERTY" bitmask="true">
      <description>Mode properties.</description>
      <entry value="1" name="MAV_MODE_PROPERTY_ADVANCED">
        <description>If set, this mode is an advanced mode.</description>
      </entry>
      <entry value="2" name="MAV_MODE_PROPERTY_NOT_USER_SELECTABLE">
        <description>If set, this mode should not be added to the list of selectable modes.</description>
      </entry>
    </enum>
  </enums>
  <messages>
    <message id="52100" name="PARAFOIL_STATUS">
      <description>Flight-software status at 1-5 Hz: submode, frame timing against budget, wind table, guidance output.</description>
      <field type="uint64_t" name="time_usec" units="us">Sample time of the last frame (simulation or monotonic time).</field>
      <field type="uint32_t" name="frame_count">Frames run since start.</field>
      <field type="uint32_t" name="overruns">Frames that ran over the frame budget or missed their deadline (late_start + over_budget of PARAFOIL_INTEGRITY).</field>
      <field type="float" name="frame_p50_ms" units="ms">Median frame execution time.</field>
      <field type="float" name="frame_p99_ms" units="ms">99th percentile frame execution time.</field>
      <field type="float" name="frame_max_ms" units="ms">Longest frame execution time.</field>
      <field type="uint32_t" name="wind_table_version">Version of the active wind table (0: none).</field>
      <field type="uint16_t" name="wind_table_layers">Layers in the active wind table.</field>
      <field type="uint8_t" name="submode" enum="PARAFOIL_SUBMODE">Active submode.</field>
      <field type="uint8_t" name="landing_point_set">1 when a landing point has been uploaded.</field>
      <field type="float" name="hdg_cmd_deg" units="deg">Guidance heading command, air heading, NED.</field>
      <field type="float" name="hdr_cmd_deg_s" units="deg/s">Guidance heading-rate command (positive right).</field>
      <field type="float" name="line_left" units="norm">Commanded left line, fraction of maximum stroke [0, 1].</field>
      <field type="float" name="line_right" units="norm">Commanded right line, fraction of maximum stroke [0, 1].</field>
      <field type="uint32_t" name="gnd_unsigned_refused">Ground packets refused for having no signature.</field>
      <field type="uint32_t" name="gnd_badsig_refused">Ground packets refused for a signature not made with the vehicle's key.</field>
      <extensions/>
      <field type="uint32_t" name="gnd_stale_refused">Ground packets refused for a signed timestamp not after their stream's last (a replay), or a new stream starting over a minute behind the vehicle's clock.</field>
      <field type="uint32_t" name="gnd_future_refused">Ground packets refused for a signed timestamp over a minute ahead of the vehicle's clock.</field>
      <field type="uint32_t" name="injected_failures">Sensor failures injected by MAV_CMD_INJECT_FAILURE in force: bit n set for FAILURE_UNIT n (flightsw/failures.py).</field>
    </message>
    <message id="52101" name="PARAFOIL_RADALT">
      <description>Radar altimeter sample. DISTANCE_SENSOR carries cm in a uint16 (655.35 m maximum) and the radar is valid up to 1500 m, so the project carries it here as float metres with a validity flag.</description>
      <field type="uint64_t" name="time_usec" units="us">Sample time (simulation time).</field>
      <field type="float" name="height_agl_m" units="m">Height above ground level; NaN when not valid.</field>
      <field type="float" name="max_range_m" units="m">Maximum valid range of the sensor.</field>
      <field type="uint8_t" name="valid">1 when the height is within range and the reading is good.</field>
    </message>
    <message id="52102" name="WIND_TABLE_COUNT">
      <description>Ground to vehicle: start of a wind-table upload of `count` layers (MAVLink mission protocol style).</description>
      <field type="uint8_t" name="target_system">System ID.</field>
      <field type="uint8_t" name="target_component">Component ID.</field>
      <field type="uint32_t" name="version">Version of the table being uploaded (must exceed the active one).</field>
      <field type="uint16_t" name="count">Number of layers.</field>
    </message>
    <message id="52103" name="WIND_TABLE_REQUEST">
      <description>Vehicle to ground: send layer `seq` of the upload `version`.</description>
      <field type="uint8_t" name="target_system">System ID.</field>
      <field type="uint8_t" name="target_component">Component ID.</field>
      <field type="uint32_t" name="version">Version of the upload.</field>
      <field type="uint16_t" name="seq">Requested layer index, from 0.</field>
    </message>
    <message id="52104" name="WIND_TABLE_ITEM">
      <description>Ground to vehicle: one wind layer (horizontal wind over the landing point frame's origin, NED).</description>
      <field type="uint8_t" name="target_system">System ID.</field>
      <field type="uint8_t" name="target_component">Component ID.</field>
      <field type="uint32_t" name="version">Version of the upload.</field>
      <field type="uint16_t" name="seq">Layer index, from 0.</field>
      <field type="float" name="altitude_m" units="m">Altitude above the landing point.</field>
      <field type="float" name="wind_north_mps" units="m/s">Wind velocity towards north (air mass over ground).</field>
      <field type="float" name="wind_east_mps" units="m/s">Wind velocity towards east.</field>
    </message>
    <message id="52105" name="WIND_TABLE_ACK">
      <description>Vehicle to ground: result of the upload `version`.</description>
      <field type="uint8_t" name="target_system">System ID.</field>
      <field type="uint8_t" name="target_component">Component ID.</field>
      <field type="uint32_t" name="version">Version of the upload.</field>
      <field type="uint8_t" name="result" enum="WIND_TABLE_RESULT">Result.</field>
      <field type="uint16_t" name="seq">Layer the result refers to (for errors), else count.</field>
    </message>
    <message id="52106" name="PARAFOIL_SIM_STATE">
      <description>Simulator truth for the ground station and tests (not sent to the flight software).</description>
      <field type="uint64_t" name="time_usec" units="us">Simulation time.</field>
      <field type="float" name="north_m" units="m">True position north of the landing point.</field>
      <field type="float" name="east_m" units="m">True position east of the landing point.</field>
      <field type="float" name="altitude_m" units="m">True altitude above the landing point.</field>
      <field type="float" name="vn_mps" units="m/s">True ground velocity north.</field>
      <field type="float" name="ve_mps" units="m/s">True ground velocity east.</field>
      <field type="float" name="vd_mps" units="m/s">True ground velocity down.</field>
      <field type="float" name="yaw_deg" units="deg">True yaw, NED.</field>
      <field type="float" name="line_left" units="norm">Left winch position, fraction of maximum stroke.</field>
      <field type="float" name="line_right" units="norm">Right winch position, fraction of maximum stroke.</field>
      <field type="uint32_t" name="can_valid">Valid line-command frames received.</field>
      <field type="uint32_t" name="can_bad_crc">Frames dropped for a bad end-to-end CRC.</field>
      <field type="uint32_t" name="can_stale">Frames dropped for a repeated or stale rolling counter.</field>
      <field type="uint16_t" name="flags" enum="PARAFOIL_SIM_FLAGS" display="bitmask">State flags.</field>
    </message>
    <message id="52107" name="PARAFOIL_TASK_TIMING">
      <description>Timing books of one task of the flight software's task table, at about 1 Hz round robin and at the end of a flight.</description>
      <field type="uint64_t" name="time_usec" units="us">Sample time of the last frame.</field>
      <field type="uint8_t" name="task_index">Position of the task in the task table, from 0.</field>
      <field type="uint8_t" name="task_count">Tasks in the task table.</field>
      <field type="char[8]" name="name">Task name: a core (pnav, pmng, pgui, pcon) or an I/O task of the onboard process (lines, tlm, integ, hbeat, rerun), flightsw/pgnc.py task_table.</field>
      <field type="uint16_t" name="divider">Runs (or, beside the frame, starts) every this many frames.</field>
      <field type="uint8_t" name="beside">1 for a task in its own rate group, beside the frame.</field>
      <field type="float" name="budget_ms" units="ms">Execution-time budget of one run.</field>
      <field type="uint32_t" name="runs">Runs booked.</field>
      <field type="float" name="p50_ms" units="ms">Median execution time.</field>
      <field type="float" name="p99_ms" units="ms">99th percentile execution time.</field>
      <field type="float" name="max_ms" units="ms">Longest execution time.</field>
      <field type="uint32_t" name="over_budget">Runs longer than the budget.</field>
      <field type="uint32_t" name="slot_misses">Beside task: results not ready at their slot (the output in force was kept).</field>
      <field type="uint32_t" name="faults">Runs that raised or returned a non-finite output (caught; the core was reset).</field>
    </message>
    <message id="52108" name="PARAFOIL_INTEGRITY">
      <description>Flight-software integrity counters at 1 Hz: sensor samples refused at the link boundary by reason, bad datagrams, core faults, frame overruns by cause.</description>
      <field type="uint64_t" name="time_usec" units="us">Sample time of the last frame.</field>
      <field type="uint32_t" name="refused_non_finite">Sensor samples refused for a NaN or infinite field.</field>
      <field type="uint32_t" name="refused_out_of_range">Sensor samples refused for a field outside its physical range.</field>
      <field type="uint32_t" name="refused_bad_quaternion">Attitude samples refused for a quaternion that is not unit.</field>
      <field type="uint32_t" name="refused_gps_jump">GPS fixes refused as inconsistent with the last fix and the time since.</field>
      <field type="uint32_t" name="refused_time_order">Samples refused for a time before the last one of their sensor.</field>
      <field type="uint32_t" name="refused_time_future">Samples refused for a time ahead of the frame.</field>
      <field type="uint32_t" name="refused_radalt_inconsistent">Radar heights refused as inconsistent with the GPS height.</field>
      <field type="uint32_t" name="bad_datagrams">Sensor-link datagrams with unparseable bytes (truncated, bad CRC, garbage).</field>
      <field type="uint32_t" name="duplicate_samples">Sensor batches the simulator re-sent (lockstep), answered again.</field>
      <field type="uint32_t" name="core_faults">Core faults caught at the frame, all tasks (per task in PARAFOIL_TASK_TIMING).</field>
      <field type="uint32_t" name="frames_late_start">Frames that missed their deadline within budget: they started late (the host).</field>
      <field type="uint32_t" name="frames_over_budget">Frames whose execution exceeded the frame budget once any stop of the machine is taken out (the flight software).</field>
      <field type="uint32_t" name="guidance_slot_misses">Guidance cycles not ready at their slot.</field>
      <field type="float" name="frame_cpu_p99_ms" units="ms">99th percentile of the frame thread's CPU time per frame (wall time far above it: the frame was waiting, not computing).</field>
      <field type="float" name="frame_cpu_max_ms" units="ms">Largest CPU time of the frame thread in one frame.</field>
      <field type="uint32_t" name="frames_host_paused">Frames over budget only because the machine stopped during them (seen by the flight software's host watch).</field>
    </message>
    <message id="52109" name="PARAFOIL_TOUCHDOWN">
      <description>Simulator to ground: the ground crossing, interpolated between the last two frames (sent a few times on the truth link when the vehicle lands).</description>
      <field type="double" name="t_s" units="s">Simulation time of the touchdown.</field>
      <field type="double" name="north_m" units="m">Touchdown position north of the landing point.</field>
      <field type="double" name="east_m" units="m">Touchdown position east of the landing point.</field>
      <field type="double" name="miss_m" units="m">Horizontal distance from the landing point.</field>
      <field type="double" name="heading_deg" units="deg">Yaw at touchdown, [0, 360).</field>
      <field type="double" name="ground_speed_mps" units="m/s">Horizontal ground speed at touchdown.</field>
      <field type="double" name="sink_mps" units="m/s">Vertical speed at touchdown, positive down.</field>
    </message>
    <message id="52110" name="PARAFOIL_SUBMODE_CHANGE">
      <description>Flight software to ground: the submode changed (sent once per change, beside a STATUSTEXT for people).</description>
      <field type="uint64_t" name="time_usec" units="us">Sample time of the frame that changed it.</field>
      <field type="uint8_t" name="submode" enum="PARAFOIL_SUBMODE">New submode.</field>
      <field type="uint8_t" name="previous" enum="PARAFOIL_SUBMODE">Submode before.</field>
      <field type="float" name="height_agl_m" units="m">Navigation height above the landing point's ground at the change.</field>
    </message>
    <message id="52111" name="PARAFOIL_WIND">
      <description>Flight software to ground with the telemetry (5 Hz): the wind the guidance works with. The active table's wind at the vehicle's height and the onboard estimate there (their difference is the knowledge error the guidance adds to the table down to the ground), and the wind drift over the remaining descent the last guidance cycle computed from them (the landing point's air position is minus the drift).</description>
      <field type="uint64_t" name="time_usec" units="us">Sample time of the frame.</field>
      <field type="uint32_t" name="wind_table_version">Version of the active wind table (0: none).</field>
      <field type="float" name="height_agl_m" units="m">Navigation height above the landing point's ground.</field>
      <field type="float" name="table_wind_north_mps" units="m/s">Wind of the active table at that height, towards north (air mass over ground).</field>
      <field type="float" name="table_wind_east_mps" units="m/s">Wind of the active table at that height, towards east.</field>
      <field type="float" name="estimate_wind_north_mps" units="m/s">Onboard wind estimate at the vehicle, towards north.</field>
      <field type="float" name="estimate_wind_east_mps" units="m/s">Onboard wind estimate at the vehicle, towards east.</field>
      <field type="float" name="drift_north_m" units="m">Wind drift over the remaining descent, north, as the last guidance cycle computed it (0 before the first).</field>
      <field type="float" name="drift_east_m" units="m">Wind drift over the remaining descent, east, as the last guidance cycle computed it.</field>
      <extensions/>
      <field type="float" name="estimate_wind_sigma_mps" units="m/s">1-sigma of the wind estimate, the larger of its north and east ones (NaN: the navigation keeps no covariance).</field>
      <field type="float" name="airspeed_sl_mps" units="m/s">Estimated horizontal airspeed in straight flight, sea-level equivalent (NaN: not estimated).</field>
      <field type="float" name="sink_sl_mps" units="m/s">Estimated still-air sink in straight flight, sea-level equivalent, positive down (NaN: not estimated).</field>
      <field type="float" name="pos_sigma_m" units="m">1-sigma of the horizontal position, the larger of north and east (NaN: no covariance).</field>
    </message>
    <message id="52112" name="PARAFOIL_GUIDANCE">
      <description>Flight software to ground with the telemetry (5 Hz): the terminal guidance logic of thesis section 6.3, its plan in force and its books. The counts are cumulative since start, so a dropped message loses no event.</description>
      <field type="uint64_t" name="time_usec" units="us">Sample time of the frame.</field>
      <field type="uint8_t" name="submode" enum="PARAFOIL_SUBMODE">Active submode.</field>
      <field type="uint8_t" name="law" enum="PARAFOIL_GUIDANCE_LAW">Law of the guidance output in force.</field>
      <field type="uint8_t" name="plan_status" enum="PARAFOIL_PLAN_STATUS">Class of the plan in force.</field>
      <field type="char[16]" name="plan_method">Method of the plan in force: spo, tpo, dubins, point_to_target or none.</field>
      <field type="uint8_t" name="optimal_available">1 when the last search found an optimal plan (the ENEMNG exit condition).</field>
      <field type="uint8_t" name="backup_active">1 while the Point-to-Target backup is flown.</field>
      <field type="uint8_t" name="pgui_cycle_counter">PguiCycCounter: PGUI cycles since the last scheduled re-plan (1 = a re-plan cycle).</field>
      <field type="uint16_t" name="sol_lost_counter">SolLostCounter: failed searches in a row.</field>
      <field type="uint32_t" name="searches">Plan searches since start.</field>
      <field type="uint16_t" name="suboptimal_accepted">Sub-optimal plans put in force (SuboptimalTrgThrs reached).</field>
      <field type="uint16_t" name="suboptimal_after">Failed searches in a row, the accepting one included, before the last sub-optimal plan was put in force (0: none yet).</field>
      <field type="uint16_t" name="backup_entries">Times the backup was entered.</field>
      <field type="uint16_t" name="backup_recoveries">Times a plan was found again in the backup and put in force.</field>
      <field type="float" name="solve_ms" units="ms">Wall time of the last search.</field>
      <field type="float" name="energy_excess_m" units="m">Air path available minus needed, from the guidance (NaN: unknown).</field>
      <field type="uint8_t" name="no_fly_zones">No-fly zones the guidance plans around.</field>
    </message>
    <message id="435" name="AVAILABLE_MODES">
      <description>Get information about a particular flight modes (here: the submodes, none selectable by the user). Requested with MAV_CMD_REQUEST_MESSAGE, param2 0 for all or the index.</description>
      <field type="uint8_t" name="number_modes">The total number of available modes for the current vehicle type.</field>
      <field type="uint8_t" name="mode_index">The current mode index within number_modes, indexed from 1.</field>
      <field type="uint8_t" name="standard_mode" enum="MAV_STANDARD_MODE">Standard mode.</field>
      <field type="uint32_t" name="custom_mode">A bitfield for use for autopilot-specific flags</field>
      <field type="uint32_t" name="properties" enum="MAV_MODE_PROPERTY">Mode properties.</field>
      <field type="char[35]" name="mode_name">Name of custom mode, with null termination character. Should be omitted for standard modes.</field>
    </message>
    <message id="436" name="CURRENT_MODE">
      <description>Get the current mode (here: the submode). Emitted on any change and at 1 Hz.</description>
      <field type="uint8_t" name="standard_mode" enum="MAV_STANDARD_MODE">Standard mode.</field>
      <field type="uint32_t" name="custom_mode">A bitfield for use for autopilot-specific flags</field>
      <field type="uint32_t" name="intended_custom_mode" invalid="0">The custom_mode of the mode that was last commanded by the user. 0 indicates the intended custom mode is unknown/not supplied</field>
    </message>
  </messages>
</mavlink>
