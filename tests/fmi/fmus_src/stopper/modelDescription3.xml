<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="stopper" instantiationToken="{5d0b6f51-7c0e-4d38-9a4f-0c1d2e3f4a53}"
    description="hand-written test FMU: asks to end the simulation at stop_at; aliases, Int8, a structural parameter"
    generationTool="hand" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="stopper" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="stop_at" valueReference="1" causality="parameter" variability="fixed" start="1e9"/>
    <Float64 name="u" valueReference="2" causality="input" start="1"><Alias name="u_alias"/></Float64>
    <Float64 name="x" valueReference="3" causality="output" initial="exact" start="0"><Alias name="x_alias"/></Float64>
    <Float64 name="y" valueReference="4" causality="output" initial="exact" start="2"><Alias name="y_alias"/></Float64>
    <Int32 name="n" valueReference="5" causality="output" variability="discrete" initial="exact" start="0"/>
    <Int8 name="offset" valueReference="6" causality="parameter" variability="fixed" start="0"/>
    <UInt64 name="n_buf" valueReference="7" causality="structuralParameter" variability="fixed" start="1"/>
    <Float64 name="buf_len" valueReference="8" causality="output" variability="discrete" initial="exact" start="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="4" dependencies="2"/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
