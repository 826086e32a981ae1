<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="ticker" instantiationToken="{8c4e810f-3df3-4a00-8276-176fa3c9f003}"
    description="hand-written test FMU: feed-through gain, integrator reset by periodic time events"
    generationTool="hand" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="ticker" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Speed" unit="m/s"/>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="k" valueReference="1" causality="parameter" variability="tunable" start="2"/>
    <Float64 name="period" valueReference="2" causality="parameter" variability="fixed" start="0.3" unit="s"/>
    <Float64 name="fail_time" valueReference="3" causality="parameter" variability="fixed" start="1e9" unit="s"/>
    <Float64 name="u" valueReference="4" description="speed in" causality="input" declaredType="Speed" start="0"/>
    <Float64 name="y" valueReference="5" description="k u" causality="output" declaredType="Speed"/>
    <Float64 name="x" valueReference="6" description="integral of u since the last event" causality="output" initial="exact" start="0" unit="m"/>
    <Int32 name="n" valueReference="7" description="number of events" causality="output" variability="discrete" initial="exact" start="0"/>
    <Boolean name="flag" valueReference="8" description="n is odd" causality="output" variability="discrete" initial="exact" start="false"/>
    <String name="label" valueReference="9" causality="parameter" variability="fixed"><Start value="ticker"/></String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="5" dependencies="4"/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="7"/>
    <Output valueReference="8" dependencies=""/>
    <InitialUnknown valueReference="5" dependencies="1 4"/>
  </ModelStructure>
</fmiModelDescription>
