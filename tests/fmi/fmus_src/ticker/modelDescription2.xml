<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ticker" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}"
    description="hand-written test FMU: feed-through gain, integrator reset by periodic time events"
    generationTool="hand" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="ticker" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Speed"><Real unit="m/s"/></SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="tunable" initial="exact"><Real start="2"/></ScalarVariable>
    <ScalarVariable name="period" valueReference="1" causality="parameter" variability="fixed" initial="exact"><Real start="0.3" unit="s"/></ScalarVariable>
    <ScalarVariable name="fail_time" valueReference="2" causality="parameter" variability="fixed" initial="exact"><Real start="1e9" unit="s"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="3" description="speed in" causality="input" variability="continuous"><Real declaredType="Speed" start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="4" description="k u" causality="output" variability="continuous"><Real declaredType="Speed"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="5" description="integral of u since the last event" causality="output" variability="continuous" initial="exact"><Real start="0" unit="m"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="0" description="number of events" causality="output" variability="discrete" initial="exact"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="flag" valueReference="0" description="n is odd" causality="output" variability="discrete" initial="exact"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="0" causality="parameter" variability="fixed" initial="exact"><String start="ticker"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="4"/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7"/>
      <Unknown index="8" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5" dependencies="1 4"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
