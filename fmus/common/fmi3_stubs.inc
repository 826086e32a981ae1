/* FMI 3.0 functions the cosim C models do not support: each logs and returns fmi3Error.
 * Define HAVE_<function> before including to provide your own.
 * Generated once from fmpy/c-code/fmi3FunctionTypes.h; included by fmi3_cs.c. */

#ifndef HAVE_fmi3InstantiateModelExchange
fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage) {
    return NULL;
}
#endif

#ifndef HAVE_fmi3InstantiateScheduledExecution
fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    return NULL;
}
#endif

#ifndef HAVE_fmi3GetFloat32
fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Float32 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetFloat32");
}
#endif

#ifndef HAVE_fmi3GetInt8
fmi3Status fmi3GetInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Int8 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetInt8");
}
#endif

#ifndef HAVE_fmi3GetUInt8
fmi3Status fmi3GetUInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt8 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetUInt8");
}
#endif

#ifndef HAVE_fmi3GetInt16
fmi3Status fmi3GetInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Int16 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetInt16");
}
#endif

#ifndef HAVE_fmi3GetUInt16
fmi3Status fmi3GetUInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt16 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetUInt16");
}
#endif

#ifndef HAVE_fmi3GetUInt32
fmi3Status fmi3GetUInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt32 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetUInt32");
}
#endif

#ifndef HAVE_fmi3GetInt64
fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Int64 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetInt64");
}
#endif

#ifndef HAVE_fmi3GetUInt64
fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt64 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetUInt64");
}
#endif

#ifndef HAVE_fmi3GetString
fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3String values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetString");
}
#endif

#ifndef HAVE_fmi3GetBinary
fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetBinary");
}
#endif

#ifndef HAVE_fmi3GetClock
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Clock values[]) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetClock");
}
#endif

#ifndef HAVE_fmi3SetFloat32
fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Float32 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetFloat32");
}
#endif

#ifndef HAVE_fmi3SetInt8
fmi3Status fmi3SetInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int8 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetInt8");
}
#endif

#ifndef HAVE_fmi3SetUInt8
fmi3Status fmi3SetUInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt8 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetUInt8");
}
#endif

#ifndef HAVE_fmi3SetInt16
fmi3Status fmi3SetInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int16 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetInt16");
}
#endif

#ifndef HAVE_fmi3SetUInt16
fmi3Status fmi3SetUInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt16 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetUInt16");
}
#endif

#ifndef HAVE_fmi3SetUInt32
fmi3Status fmi3SetUInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt32 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetUInt32");
}
#endif

#ifndef HAVE_fmi3SetInt64
fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int64 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetInt64");
}
#endif

#ifndef HAVE_fmi3SetUInt64
fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt64 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetUInt64");
}
#endif

#ifndef HAVE_fmi3SetString
fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3String values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetString");
}
#endif

#ifndef HAVE_fmi3SetBinary
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetBinary");
}
#endif

#ifndef HAVE_fmi3SetClock
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Clock values[]) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetClock");
}
#endif

#ifndef HAVE_fmi3GetNumberOfVariableDependencies
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference, size_t* nDependencies) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetNumberOfVariableDependencies");
}
#endif

#ifndef HAVE_fmi3GetVariableDependencies
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent, size_t elementIndicesOfDependent[], fmi3ValueReference independents[], size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[], size_t nDependencies) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetVariableDependencies");
}
#endif

#ifndef HAVE_fmi3GetDirectionalDerivative
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetDirectionalDerivative");
}
#endif

#ifndef HAVE_fmi3GetAdjointDerivative
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetAdjointDerivative");
}
#endif

#ifndef HAVE_fmi3EnterConfigurationMode
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    (void)0;
    UNSUPPORTED(instance, "fmi3EnterConfigurationMode");
}
#endif

#ifndef HAVE_fmi3ExitConfigurationMode
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    (void)0;
    UNSUPPORTED(instance, "fmi3ExitConfigurationMode");
}
#endif

#ifndef HAVE_fmi3GetIntervalDecimal
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetIntervalDecimal");
}
#endif

#ifndef HAVE_fmi3GetIntervalFraction
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetIntervalFraction");
}
#endif

#ifndef HAVE_fmi3GetShiftDecimal
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Float64 shifts[]) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetShiftDecimal");
}
#endif

#ifndef HAVE_fmi3GetShiftFraction
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetShiftFraction");
}
#endif

#ifndef HAVE_fmi3SetIntervalDecimal
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Float64 intervals[]) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetIntervalDecimal");
}
#endif

#ifndef HAVE_fmi3SetIntervalFraction
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetIntervalFraction");
}
#endif

#ifndef HAVE_fmi3SetShiftDecimal
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetShiftDecimal");
}
#endif

#ifndef HAVE_fmi3SetShiftFraction
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetShiftFraction");
}
#endif

#ifndef HAVE_fmi3EvaluateDiscreteStates
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    (void)0;
    UNSUPPORTED(instance, "fmi3EvaluateDiscreteStates");
}
#endif

#ifndef HAVE_fmi3UpdateDiscreteStates
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean* discreteStatesNeedUpdate, fmi3Boolean* terminateSimulation, fmi3Boolean* nominalsOfContinuousStatesChanged, fmi3Boolean* valuesOfContinuousStatesChanged, fmi3Boolean* nextEventTimeDefined, fmi3Float64* nextEventTime) {
    (void)0;
    UNSUPPORTED(instance, "fmi3UpdateDiscreteStates");
}
#endif

#ifndef HAVE_fmi3EnterContinuousTimeMode
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    (void)0;
    UNSUPPORTED(instance, "fmi3EnterContinuousTimeMode");
}
#endif

#ifndef HAVE_fmi3CompletedIntegratorStep
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean* enterEventMode, fmi3Boolean* terminateSimulation) {
    (void)0;
    UNSUPPORTED(instance, "fmi3CompletedIntegratorStep");
}
#endif

#ifndef HAVE_fmi3SetTime
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetTime");
}
#endif

#ifndef HAVE_fmi3SetContinuousStates
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[], size_t nContinuousStates) {
    (void)0;
    UNSUPPORTED(instance, "fmi3SetContinuousStates");
}
#endif

#ifndef HAVE_fmi3GetContinuousStateDerivatives
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t nContinuousStates) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetContinuousStateDerivatives");
}
#endif

#ifndef HAVE_fmi3GetEventIndicators
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetEventIndicators");
}
#endif

#ifndef HAVE_fmi3GetContinuousStates
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetContinuousStates");
}
#endif

#ifndef HAVE_fmi3GetNominalsOfContinuousStates
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetNominalsOfContinuousStates");
}
#endif

#ifndef HAVE_fmi3GetNumberOfEventIndicators
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t* nEventIndicators) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetNumberOfEventIndicators");
}
#endif

#ifndef HAVE_fmi3GetNumberOfContinuousStates
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t* nContinuousStates) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetNumberOfContinuousStates");
}
#endif

#ifndef HAVE_fmi3GetOutputDerivatives
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    (void)0;
    UNSUPPORTED(instance, "fmi3GetOutputDerivatives");
}
#endif

#ifndef HAVE_fmi3ActivateModelPartition
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference, fmi3Float64 activationTime) {
    (void)0;
    UNSUPPORTED(instance, "fmi3ActivateModelPartition");
}
#endif
