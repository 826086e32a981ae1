<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="1.0" modelName="ticker" modelIdentifier="ticker"
    guid="{8c4e810f-3df3-4a00-8276-176fa3c9f001}" numberOfContinuousStates="0"
    numberOfEventIndicators="0" generationTool="hand"
    description="hand-written test FMU: feed-through gain, integrator reset by periodic time events">
  <ModelVariables>
    <ScalarVariable name="k" valueReference="0" variability="parameter"><Real start="2"/></ScalarVariable>
    <ScalarVariable name="period" valueReference="1" variability="parameter"><Real start="0.3" unit="s"/></ScalarVariable>
    <ScalarVariable name="fail_time" valueReference="2" variability="parameter"><Real start="1e9" unit="s"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="3" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="4" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="x" valueReference="5" causality="output"><Real start="0" unit="m"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="output" variability="discrete"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="flag" valueReference="0" causality="output" variability="discrete"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="0" variability="parameter"><String start="ticker"/></ScalarVariable>
  </ModelVariables>
  <Implementation>
    <CoSimulation_StandAlone>
      <Capabilities canHandleVariableCommunicationStepSize="true"/>
    </CoSimulation_StandAlone>
  </Implementation>
</fmiModelDescription>
