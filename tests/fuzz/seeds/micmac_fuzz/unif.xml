<?xml version="1.0" ?>
<ExportAPERO>
  <OrientationConique>
    <OrIntImaM2C><I00>0 0</I00><V10>1 0</V10><V01>0 1</V01></OrIntImaM2C>
    <TypeProj>eProjStenope</TypeProj>
    <ZoneUtileInPixel>true</ZoneUtileInPixel>
    <FileInterne>Ori-F/AutoCal_Foc-1_Cam-fuzz.xml</FileInterne>
    <RelativeNameFI>true</RelativeNameFI>
    <Externe>
      <AltiSol>0</AltiSol>
      <KnownConv>eConvApero_DistM2C</KnownConv>
      <Centre>10 20 100</Centre>
      <ParamRotation>
        <CodageMatr>
          <L1>1 0 0</L1>
          <L2>0 -1 0</L2>
          <L3>0 0 -1</L3>
        </CodageMatr>
      </ParamRotation>
    </Externe>
    <Verif>
      <Tol>0.5</Tol>
      <Appuis><Num>0</Num><Im>400 300</Im><Ter>10 20 0</Ter></Appuis>
    </Verif>
    <ConvOri><KnownConv>eConvApero_DistM2C</KnownConv></ConvOri>
  </OrientationConique>
</ExportAPERO>
%%
<?xml version="1.0" ?>
<ExportAPERO>
  <CalibrationInternConique>
    <KnownConv>eConvApero_DistM2C</KnownConv>
    <PP>400 300</PP>
    <F>1000</F>
    <SzIm>800 600</SzIm>
    <CalibDistortion><ModUnif><TypeModele>eModeleEbner</TypeModele><Params>0.001</Params><Params>0.0001</Params></ModUnif></CalibDistortion>
  </CalibrationInternConique>
</ExportAPERO>
