<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="stopper" guid="{5d0b6f51-7c0e-4d38-9a4f-0c1d2e3f4a52}"
    description="hand-written test FMU: asks to end the simulation at stop_at (fmi2Discard + fmi2Terminated)"
    generationTool="hand" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="stopper" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="stop_at" valueReference="0" causality="parameter" variability="fixed" initial="exact"><Real start="1e9"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="2" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="offset" valueReference="0" causality="parameter" variability="fixed" initial="exact"><Integer start="0" min="-5" max="100"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="1" causality="output" variability="discrete" initial="exact"><Integer start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies="2"/>
      <Unknown index="6" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4" dependencies="2"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
