<?xml version="1.0" encoding="utf-8"?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
    <StartTime>0.0</StartTime>
    <BaseStepSize>0.001</BaseStepSize>
    <Algorithm>fixedStep</Algorithm>
    <Simulators>
        <Simulator name="first" source="lag.fmu" stepSize="0.001">
            <InitialValues>
                <InitialValue variable="u"><Real value="1.0"/></InitialValue>
                <InitialValue variable="T"><Real value="0.1"/></InitialValue>
            </InitialValues>
        </Simulator>
        <Simulator name="second" source="lag.fmu">
            <InitialValues>
                <InitialValue variable="k"><Real value="3.0"/></InitialValue>
                <InitialValue variable="T"><Real value="0.2"/></InitialValue>
            </InitialValues>
        </Simulator>
    </Simulators>
    <Connections>
        <VariableConnection>
            <Variable simulator="first" name="y"/>
            <Variable simulator="second" name="u"/>
        </VariableConnection>
    </Connections>
</OspSystemStructure>
